// End-to-end: solve() on every example mesh under constraint sets whose moved configuration
// overlaps itself, each result re-certified independently of what solve() reports.
#include <injective_param/injective_param.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>

using namespace injective_param;

namespace {

struct Example {
  std::string name;
  MeshData data;
  Eigen::MatrixX2d tutte;  // to place targets relative to an injective layout
  std::vector<int> loop;
};

Example load(const std::string& file) {
  Example e;
  e.name = file;
  e.data = read_mesh(std::string(INJECTIVE_PARAM_DATA_DIR) + "/" + file);
  e.tutte = tutte_embedding(e.data.V, e.data.F);
  e.loop = analyze_topology(e.data.F, static_cast<int>(e.data.V.rows())).boundary_loops.front();
  return e;
}

int nearest(const Eigen::MatrixX2d& UV, double u, double v) {
  Eigen::Index best;
  (UV.rowwise() - Eigen::RowVector2d(u, v)).rowwise().squaredNorm().minCoeff(&best);
  return static_cast<int>(best);
}

Eigen::Vector2d at(const Eigen::MatrixX2d& UV, int v) { return UV.row(v).transpose(); }

// Re-checks the result with verify() and the constraints directly, not trusting Result.
void require_certified(const Example& e, const ConstraintMap& constraints, const Result& result) {
  INFO(e.name << ": " << result.message);
  REQUIRE(result.success);
  const Certificate c = verify(e.data.V, e.data.F, result.uv, constraints);
  CHECK(c.injective);
  CHECK(c.flipped == 0);
  CHECK(c.simple_boundary);
  const double diagonal = (result.uv.colwise().maxCoeff() - result.uv.colwise().minCoeff()).norm();
  for (const auto& [v, target] : constraints) CHECK((at(result.uv, v) - target).norm() <= 1e-9 * diagonal);
  CHECK(std::isfinite(result.energy));
  CHECK(result.energy >= 4.0);
  CHECK(result.folded_constraints.empty());
}

// The saddle's centre vertex stays free while its neighbours are constrained to their Tutte
// positions mirrored: a clockwise link, inside which no point makes the fan counter-clockwise, so
// no layout exists.
ConstraintMap mirrored_link(const Example& e) {
  const int centre = nearest(e.tutte, 0, 0);
  ConstraintMap mirrored;
  for (Eigen::Index f = 0; f < e.data.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (e.data.F(f, c) == centre)
        for (int k = 1; k < 3; ++k) {
          const int w = e.data.F(f, (c + k) % 3);
          mirrored[w] = Eigen::Vector2d(2 * e.tutte(centre, 0) - e.tutte(w, 0), e.tutte(w, 1));
        }
  return mirrored;
}

// The bumpy square's vertices nearest (-0.6, 0) and (0.6, 0) trade places: the jump leaves them
// folded, a pull certifies (a case that reaches every stage quickly).
ConstraintMap swapped_pair(const Example& e) {
  const int a = nearest(e.tutte, -0.6, 0), b = nearest(e.tutte, 0.6, 0);
  return {{a, at(e.tutte, b)}, {b, at(e.tutte, a)}};
}

// The saddle's bundled example constraints (examples/data/saddle_scattered.constraints).
ConstraintMap saddle_scattered(const Example& e) {
  return read_constraints(std::string(INJECTIVE_PARAM_DATA_DIR) + "/saddle_scattered.constraints",
                          static_cast<int>(e.data.V.rows()));
}

const char* kExamples[] = {"saddle.obj", "sphere_cap.off", "wavy_disk.ply", "cylinder_270.obj", "bumpy_square.obj"};

}  // namespace

TEST_CASE("solve: constrained vertices swapped across the layout", "[solve]") {
  for (const char* file : kExamples) {
    const Example e = load(file);
    // Two vertices trade places while two others, pinned where they are, stand between their
    // paths: the middle of the layout has to swirl. (With the pinned pair as close to the
    // centre as the swapped pair, 0.6 and 0.6, flip removal still stalls on two meshes.)
    const int a = nearest(e.tutte, -0.4, 0), b = nearest(e.tutte, 0.4, 0);
    const int c = nearest(e.tutte, 0, 0.85), d = nearest(e.tutte, 0, -0.85);
    const ConstraintMap constraints{{a, at(e.tutte, b)}, {b, at(e.tutte, a)}, {c, at(e.tutte, c)}, {d, at(e.tutte, d)}};
    const Result result = solve(e.data.V, e.data.F, constraints);
    CHECK(result.flips_after_move > 0);
    require_certified(e, constraints, result);
  }
}

TEST_CASE("solve: a boundary vertex pulled through the interior", "[solve]") {
  for (const char* file : kExamples) {
    const Example e = load(file);
    const size_t k = e.loop.size();
    const int pulled = e.loop[0], left = e.loop[k / 3], right = e.loop[2 * k / 3];
    const Eigen::Vector2d opposite = -0.5 * at(e.tutte, pulled);
    const ConstraintMap constraints{{pulled, opposite}, {left, at(e.tutte, left)}, {right, at(e.tutte, right)}};
    const Result result = solve(e.data.V, e.data.F, constraints);
    CHECK(result.flips_after_move > 0);
    require_certified(e, constraints, result);
  }
}

// Each progress report names the stage that is running: in order, the reported names (repeats
// merged) are a subsequence of the stages recorded (the init's SCAF iterations report "init", a
// pull's "pull", step 7's "sd_optimizer").
static void require_progress_names_stages(const std::vector<Progress>& calls, const Result& result) {
  std::size_t next = 0;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    if (i > 0 && calls[i].stage == calls[i - 1].stage) continue;
    while (next < result.stages.size() && result.stages[next].stage != calls[i].stage) ++next;
    INFO("report " << i << ": " << calls[i].stage);
    REQUIRE(next < result.stages.size());
  }
}

// Two runs made the same stages (iterations, flips and energies) and the same layout, bit for bit.
static void require_same_run(const Result& a, const Result& b) {
  CHECK(a.success == b.success);
  CHECK(a.message == b.message);
  CHECK(a.uv == b.uv);
  CHECK(a.remesh_rounds == b.remesh_rounds);
  REQUIRE(a.stages.size() == b.stages.size());
  for (std::size_t i = 0; i < a.stages.size(); ++i) {
    INFO("stage " << i << ": " << a.stages[i].stage);
    CHECK(a.stages[i].stage == b.stages[i].stage);
    CHECK(a.stages[i].iterations == b.stages[i].iterations);
    CHECK(a.stages[i].flips_after == b.stages[i].flips_after);
    CHECK(a.stages[i].history == b.stages[i].history);
  }
}

// Every report gives the same `attempts`, here all made: the attempts run 1, 2, ..., attempts in
// turn, each new one starting with a pull, a restart's init or (after a pull that took no step)
// the flip removal of its snap; within one attempt neither the flip-removal fraction (each remesh
// round reports within its own share), nor the remeshing's (likewise), nor the pull's (each leg
// likewise) goes back.
static void require_progress_counts_attempts(const std::vector<Progress>& calls, int attempts) {
  REQUIRE(!calls.empty());
  CHECK(calls.front().attempt == 1);
  CHECK(calls.back().attempt == attempts);
  double flip_removal = 0, remesh = 0, pull = 0;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    INFO("report " << i << ": " << calls[i].stage << " " << calls[i].fraction << ", attempt " << calls[i].attempt);
    CHECK(calls[i].attempts == attempts);
    if (i > 0 && calls[i].attempt != calls[i - 1].attempt) {
      CHECK(calls[i].attempt == calls[i - 1].attempt + 1);
      CHECK((calls[i].stage == "pull" || calls[i].stage == "init" || calls[i].stage == "flip_removal"));
      flip_removal = remesh = pull = 0;
    }
    if (calls[i].stage == "flip_removal") {
      CHECK(calls[i].fraction >= flip_removal);
      flip_removal = calls[i].fraction;
    }
    if (calls[i].stage == "remesh") {
      CHECK(calls[i].fraction >= remesh);
      remesh = calls[i].fraction;
    }
    if (calls[i].stage == "pull") {
      CHECK(calls[i].fraction >= pull);
      pull = calls[i].fraction;
    }
  }
}

TEST_CASE("solve: constrained vertices dragged many rings away take the pull fallback", "[solve]") {
  const Example e = load("saddle.obj");
  const ConstraintMap constraints = saddle_scattered(e);
  // The jump leaves folds that projection cannot undo. The Winslow untangler now can (the second
  // half of this test): without it, only the pull through injective layouts works.
  Options options;
  options.flips.winslow_rounds = 0;
  std::vector<Progress> calls;
  options.progress = [&](const Progress& p) { calls.push_back(p); };
  const Result result = solve(e.data.V, e.data.F, constraints, options);
  require_progress_names_stages(calls, result);
  auto pulled = [](const Result& r) {
    return std::any_of(r.stages.begin(), r.stages.end(),
                       [](const StageStats& s) { return s.stage == "pull" && s.iterations > 0; });
  };
  CHECK(pulled(result));
  require_certified(e, constraints, result);

  const Result untangled = solve(e.data.V, e.data.F, constraints);
  CHECK_FALSE(pulled(untangled));
  require_certified(e, constraints, untangled);
}

TEST_CASE("solve: an impossible link is tried with every pull strength and step rule, and the best attempt returned", "[solve]") {
  const Example e = load("saddle.obj");
  const ConstraintMap mirrored = mirrored_link(e);
  Options options;
  options.pull_strengths = {1, 4};
  // One "pull" stage per attempt: no farthest-first groups, no turning legs, no handles; one P0.
  options.pull_groups = 1;
  options.pull_path_steps = 1;
  options.pull_handle_rings = 0;
  options.restart_inits = {};
  // Flips left by each attempt: the jump, then one pull per strength with projected Newton steps
  // and one with Hybrid's (the default pull_methods), each followed by flip removal.
  auto left_by_attempt_of = [](const Result& r) {
    std::vector<int> left{-1};
    for (const StageStats& s : r.stages) {
      if (s.stage == "pull") left.push_back(-1);
      if (s.stage == "flip_removal") left.back() = s.flips_after;
    }
    return left;
  };
  Options newton_only = options;
  newton_only.pull_methods = {SdMethod::ProjectedNewton};
  CHECK(left_by_attempt_of(solve(e.data.V, e.data.F, mirrored, newton_only)).size() == 3);
  Options no_pulls = options;
  no_pulls.pull_methods = {};
  CHECK(left_by_attempt_of(solve(e.data.V, e.data.F, mirrored, no_pulls)).size() == 1);

  std::vector<Progress> calls;
  options.progress = [&](const Progress& p) { calls.push_back(p); };
  const Result result = solve(e.data.V, e.data.F, mirrored, options);
  options.progress = nullptr;
  INFO(result.message);
  REQUIRE_FALSE(result.success);
  CHECK(result.interruption == Interruption::none);  // every attempt ran to its end
  CHECK_THAT(result.message, Catch::StartsWith("flips remain after "));
  const std::vector<int> left_by_attempt = left_by_attempt_of(result);
  REQUIRE(left_by_attempt.size() == 5);
  // Progress counts the attempts as the stages show them, and announced that many from the start.
  require_progress_counts_attempts(calls, 5);
  for (int left : left_by_attempt) CHECK(left > 0);
  const int fewest = *std::min_element(left_by_attempt.begin(), left_by_attempt.end());
  CHECK_THAT(result.message, Catch::Contains(": " + std::to_string(fewest) + " triangle(s) of P"));
  // The boundary crossings the message reports are the certificate's (none here: the folds are inside).
  REQUIRE(verify(e.data.V, e.data.F, result.uv, mirrored).boundary_intersections == 0);
  CHECK_THAT(result.message, !Catch::Contains("crosses itself"));
  const Certificate c = verify(e.data.V, e.data.F, result.uv, mirrored);
  CHECK(c.flipped + c.degenerate <= fewest);
  CHECK(c.constraints_satisfied);
  // The folds left are around the free centre, so every one has constrained corners: the result
  // names them, as the message does.
  std::vector<int> folded;
  for (Eigen::Index f = 0; f < e.data.F.rows(); ++f) {
    const Certificate face = verify(Eigen::MatrixXi(e.data.F.row(f)), result.uv);
    if (face.flipped + face.degenerate == 0) continue;
    for (int k = 0; k < 3; ++k)
      if (mirrored.count(e.data.F(f, k))) folded.push_back(e.data.F(f, k));
  }
  std::sort(folded.begin(), folded.end());
  folded.erase(std::unique(folded.begin(), folded.end()), folded.end());
  REQUIRE_FALSE(folded.empty());
  CHECK(result.folded_constraints == folded);
  CHECK_THAT(result.message, Catch::Contains("in the fans of constrained vertices " + std::to_string(folded.front())));

  // Each attempt stops remeshing at the first round that leaves no fewer flips
  // (remesh_stall_rounds = 1): only its last flip-removal round may fail to improve.
  auto rounds_after_a_stall = [](const Result& r) {
    int count = 0, fewest = std::numeric_limits<int>::max();
    bool stalled = false;
    for (const StageStats& s : r.stages) {
      if (s.stage == "pull") fewest = std::numeric_limits<int>::max(), stalled = false;
      if (s.stage != "flip_removal") continue;
      if (stalled) ++count;
      stalled = s.flips_after >= fewest;
      fewest = std::min(fewest, s.flips_after);
    }
    return count;
  };
  CHECK(rounds_after_a_stall(result) == 0);
  Options patient = options;
  patient.remesh_stall_rounds = 3;
  calls.clear();
  patient.progress = [&](const Progress& p) { calls.push_back(p); };
  CHECK(rounds_after_a_stall(solve(e.data.V, e.data.F, mirrored, patient)) > 0);
  patient.progress = nullptr;
  require_progress_counts_attempts(calls, 5);  // with several remesh rounds in an attempt

  // Every attempt fails, so each init of restart_inits starts them all over from its P0: an
  // "init" stage, then as many attempts again. The result is the fewest flips over all of them.
  Options restarted = options;
  restarted.restart_inits = {0, 2};
  calls.clear();
  restarted.progress = [&](const Progress& p) { calls.push_back(p); };
  const Result again = solve(e.data.V, e.data.F, mirrored, restarted);
  restarted.progress = nullptr;
  REQUIRE_FALSE(again.success);
  require_progress_counts_attempts(calls, 15);
  std::vector<std::vector<int>> left_by_start;
  for (const StageStats& s : again.stages) {
    if (s.stage == "init") left_by_start.emplace_back();
    if (s.stage == "pull" || s.stage == "move") left_by_start.back().push_back(-1);
    if (s.stage == "flip_removal") left_by_start.back().back() = s.flips_after;
  }
  REQUIRE(left_by_start.size() == 3);
  CHECK(left_by_start[0] == left_by_attempt);  // the first start is the run without restarts
  int fewest_overall = fewest;
  for (const std::vector<int>& left : left_by_start) {
    CHECK(left.size() == 5);
    for (int l : left) CHECK(l > 0);
    fewest_overall = std::min(fewest_overall, *std::min_element(left.begin(), left.end()));
  }
  CHECK_THAT(again.message, Catch::Contains(": " + std::to_string(fewest_overall) + " triangle(s) of P"));
  CHECK(again.flips_after_move == result.flips_after_move);
  CHECK(again.initial_energy == result.initial_energy);

  // The same run with its attempts one at a time and three at a time: the same stages, the same
  // layout bit for bit, and the same progress reports in the same order.
  for (const int threads : {1, 3}) {
    Options other = restarted;
    other.threads = threads;
    std::vector<Progress> reports;
    other.progress = [&](const Progress& p) { reports.push_back(p); };
    const Result same = solve(e.data.V, e.data.F, mirrored, other);
    INFO(threads << " thread(s)");
    require_same_run(same, again);
    REQUIRE(reports.size() == calls.size());
    for (std::size_t i = 0; i < calls.size(); ++i) {
      CHECK(reports[i].stage == calls[i].stage);
      CHECK(reports[i].attempt == calls[i].attempt);
    }
  }

  // A progress callback that throws ends the solve with that exception, whichever thread made
  // the report (attempt 2 is a pull, run beside the jump with two threads).
  for (const int threads : {1, 2}) {
    Options throwing = options;
    throwing.threads = threads;
    throwing.progress = [](const Progress& p) {
      if (p.attempt == 2) throw std::runtime_error("stopped at attempt 2");
    };
    INFO(threads << " thread(s)");
    CHECK_THROWS_WITH(solve(e.data.V, e.data.F, mirrored, throwing), "stopped at attempt 2");
    // Even an InputError, which solve() answers with a failed Result when a stage throws it.
    throwing.progress = [](const Progress& p) {
      if (p.attempt == 2) throw InputError("the caller's own");
    };
    CHECK_THROWS_AS(solve(e.data.V, e.data.F, mirrored, throwing), InputError);
  }

  // A profile sink is one struct: attempts on two threads would write it at once.
  SdProfile profile;
  Options profiled = options;
  profiled.sd.profile = &profile;
  profiled.threads = 0;
  CHECK_THROWS_WITH(solve(e.data.V, e.data.F, mirrored, profiled), Catch::Contains("must be 1 when Options::sd.profile is set"));
  profiled.threads = 1;
  CHECK_NOTHROW(solve(e.data.V, e.data.F, mirrored, profiled));
  CHECK(profile.iterations > 0);

  // A list option's bad entry is named by its index.
  options.pull_strengths = {1, -2};
  CHECK_THROWS_WITH(solve(e.data.V, e.data.F, mirrored, options),
                    "Options::pull_strengths[1] must be positive and finite, got -2");
  restarted.restart_inits = {5, -2};
  CHECK_THROWS_WITH(solve(e.data.V, e.data.F, mirrored, restarted),
                    "Options::restart_inits[1] must be a SCAF iteration count (-1 = to convergence), got -2");
  Options no_rounds;
  no_rounds.max_remesh_rounds = -1;  // its progress shares would divide by zero
  CHECK_THROWS_WITH(solve(e.data.V, e.data.F, mirrored, no_rounds), Catch::Contains("max_remesh_rounds"));
}

TEST_CASE("solve: constrained vertices trading places are pulled farthest first", "[solve]") {
  // Seven vertices of bumpy_square.obj trade places: each target is the position of another one
  // in a reference layout (the benchmark's `fold` regime, seed 1). With Hybrid's steps the jump,
  // the straight pulls and the turning paths all leave folds; pulling the farthest travellers
  // first certifies it, and so does carrying each one's 1-ring along. (Newton's straight pulls
  // certify it at once.)
  const Example e = load("bumpy_square.obj");
  const ConstraintMap swapped{{788, {-0.17832215201515145, 0.45640200524136393}},
                              {840, {-0.38592923114435934, -0.24715049924247653}},
                              {1373, {-0.84915718052268252, -0.31428653032936277}},
                              {1694, {-1.0814190991869512, -0.16227681461245691}},
                              {1744, {-1.2424927765845937, -0.11620016143882403}},
                              {1837, {-1.3967650188885852, -0.14637873515049149}},
                              {1974, {0.12666589917991472, 0.22840011110437844}}};
  Options hybrid;
  hybrid.pull_methods = {SdMethod::Hybrid};
  hybrid.compare_routes_above = 0;  // the pulls counted below stop at the first certified one
  Options without = hybrid;
  without.pull_groups = 1;
  without.pull_handle_rings = 0;
  without.restart_inits = {};  // the other routes from the one P0
  std::vector<Progress> calls;
  without.progress = [&](const Progress& p) { calls.push_back(p); };
  const Result other_routes = solve(e.data.V, e.data.F, swapped, without);
  INFO(other_routes.message);
  CHECK_FALSE(other_routes.success);
  // Every attempt made: the jump, then straight and turning (5 legs) for each of 3 strengths.
  require_progress_counts_attempts(calls, 1 + 2 * 3);

  // Carrying each constrained vertex's 1-ring along certifies it too, where those pulls did not:
  // at one of the three attempts that come after them (the handles at each strength, a leg with
  // the rings, then one without), and step 7 reports that one.
  Options handles = without;
  handles.pull_handle_rings = 1;
  calls.clear();
  handles.progress = without.progress;
  const Result handled = solve(e.data.V, e.data.F, swapped, handles);
  require_certified(e, swapped, handled);
  REQUIRE(!calls.empty());
  CHECK(calls.front().attempts == 1 + 3 * 3);
  CHECK(calls.back().stage == "sd_optimizer");
  CHECK(calls.back().attempt > 1 + 2 * 3);

  calls.clear();
  hybrid.progress = without.progress;
  const Result result = solve(e.data.V, e.data.F, swapped, hybrid);
  require_certified(e, swapped, result);
  // Announced: (the jump + 4 routes × 3 strengths) from each P0 (the first and restart_inits');
  // it stops at the first certified attempt, and step 7 reports that one.
  REQUIRE(!calls.empty());
  CHECK(calls.front().attempts == (1 + 4 * 3) * static_cast<int>(1 + Options{}.restart_inits.size()));
  CHECK(calls.back().stage == "sd_optimizer");
  CHECK(calls.back().attempt < calls.front().attempts);
  CHECK(result.flips_after_move > 0);
  // The straight pulls, one per strength, then farthest first: two groups and all, per strength.
  const long strengths = static_cast<long>(Options{}.pull_strengths.size());
  const long pulls = std::count_if(result.stages.begin(), result.stages.end(),
                                   [](const StageStats& s) { return s.stage == "pull"; });
  CHECK(pulls >= strengths + 3);
  CHECK((pulls - strengths) % 3 == 0);

  // Attempts run two and four at a time end the same: the ones after the certified attempt,
  // started alongside it, are dropped.
  hybrid.progress = nullptr;
  for (const int threads : {1, 2, 4}) {
    INFO(threads << " thread(s)");
    hybrid.threads = threads;
    require_same_run(solve(e.data.V, e.data.F, swapped, hybrid), result);
  }
  hybrid.threads = -1;
  CHECK_THROWS_WITH(solve(e.data.V, e.data.F, swapped, hybrid), Catch::Contains("Options::threads"));
}

TEST_CASE("solve: a distorted success is compared with the other routes' and never made worse", "[solve]") {
  auto count = [](const Result& r, const char* stage) {
    return std::count_if(r.stages.begin(), r.stages.end(), [&](const StageStats& s) { return s.stage == stage; });
  };
  // The saddle's scattered constraints without the untangler: the straight Newton pull certifies.
  // With the comparison asked for at any energy, the first pull of every later route and step
  // rule runs as well: farthest first, turning and handles with Newton's steps, all four with Hybrid's;
  // each certified layout goes through step 7, and the least distorted is the result.
  const Example e = load("saddle.obj");
  const ConstraintMap scattered = saddle_scattered(e);
  Options off;
  off.flips.winslow_rounds = 0;
  off.compare_routes_above = 0;
  Options on = off;
  on.compare_routes_above = 1e-9;
  std::vector<Progress> calls;
  on.progress = [&](const Progress& p) { calls.push_back(p); };
  const Result first = solve(e.data.V, e.data.F, scattered, off);
  const Result compared = solve(e.data.V, e.data.F, scattered, on);
  require_certified(e, scattered, first);
  require_certified(e, scattered, compared);
  const long legs = 1 + Options{}.pull_path_steps + static_cast<long>(std::min<std::size_t>(scattered.size(), 3)) + 2;
  REQUIRE(Options{}.pull_methods.size() == 2);
  CHECK(count(first, "pull") == 1);
  CHECK(count(compared, "pull") == 2 * legs);
  std::vector<double> optimized;
  for (const StageStats& s : compared.stages)
    if (s.stage == "sd_optimizer") optimized.push_back(s.energy_after);
  REQUIRE(optimized.size() == 8);
  CHECK(compared.energy == Approx(*std::min_element(optimized.begin(), optimized.end())).epsilon(1e-12));
  // The first certified layout's step 7 is the one a run without the comparison makes.
  REQUIRE(first.stages.back().stage == "sd_optimizer");
  CHECK(optimized.front() == first.stages.back().energy_after);
  CHECK(compared.energy <= first.energy * (1 + 1e-12));
  // The comparison's attempts are numbered on from the certified one, within the announced count.
  REQUIRE(!calls.empty());
  for (std::size_t i = 1; i < calls.size(); ++i)
    CHECK((calls[i].attempt == calls[i - 1].attempt || calls[i].attempt == calls[i - 1].attempt + 1));
  CHECK(calls.back().stage == "sd_optimizer");
  CHECK(calls.back().attempt <= calls.back().attempts);
  // The five compared pulls run side by side: the same run on one thread and on several.
  on.progress = nullptr;
  for (const int threads : {1, 2, 4}) {
    INFO(threads << " thread(s)");
    on.threads = threads;
    require_same_run(solve(e.data.V, e.data.F, scattered, on), compared);
  }
  // Below the bar (the default, 10 times the fitted P0's energy), no comparison.
  on.compare_routes_above = Options{}.compare_routes_above;
  CHECK(count(solve(e.data.V, e.data.F, scattered, on), "pull") == 1);
  for (const double bad : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    on.compare_routes_above = bad;
    CHECK_THROWS_WITH(solve(e.data.V, e.data.F, scattered, on), Catch::Contains("Options::compare_routes_above"));
  }
}

TEST_CASE("solve: the ends of a strip constrained to cross", "[solve]") {
  // cylinder_270.obj is a 61×13 grid (vertex j*61 + i); its two short ends are columns 0 and 60.
  const Example e = load("cylinder_270.obj");
  const int a0 = 0, a1 = 12 * 61, b0 = 60, b1 = 12 * 61 + 60;
  // End A upright at the left; end B placed across the middle of the strip, turned a quarter.
  const ConstraintMap constraints{{a0, {0, 0}}, {a1, {0, 1.2}}, {b0, {2.0, 1.5}}, {b1, {3.2, 1.5}}};
  const Result result = solve(e.data.V, e.data.F, constraints);
  CHECK(result.flips_after_move > 0);
  require_certified(e, constraints, result);
}

TEST_CASE("solve: no constraint, one constraint", "[solve]") {
  const Example e = load("wavy_disk.ply");
  const Result free = solve(e.data.V, e.data.F, ConstraintMap{});
  require_certified(e, {}, free);
  CHECK(free.energy <= free.initial_energy);

  const int v = nearest(e.tutte, 0.2, 0.3);
  const ConstraintMap one{{v, {10, -20}}};
  const Result moved = solve(e.data.V, e.data.F, one);
  require_certified(e, one, moved);
  CHECK(moved.uv(v, 0) == 10);
  CHECK(moved.uv(v, 1) == -20);
  CHECK(moved.flips_after_move == 0);  // a translation creates no flip
  CHECK(moved.energy == Approx(free.energy).epsilon(1e-3));
}

TEST_CASE("solve: a vertex of no face ends at (0, 0), as the warning says", "[solve]") {
  Example e = load("wavy_disk.ply");
  const auto isolated = static_cast<int>(e.data.V.rows());
  e.data.V.conservativeResize(isolated + 1, 3);
  e.data.V.row(isolated) << 5, 5, 5;
  // Two constraints that rotate and scale the layout, so step 2 would move (0, 0) elsewhere.
  const int a = nearest(e.tutte, 0.3, 0.0), b = nearest(e.tutte, -0.3, 0.0);
  const ConstraintMap constraints{{a, {4, 7}}, {b, {4, 3}}};
  const Result result = solve(e.data.V, e.data.F, constraints);
  REQUIRE(result.uv.rows() == isolated + 1);
  CHECK(result.uv(isolated, 0) == 0);
  CHECK(result.uv(isolated, 1) == 0);
  require_certified(e, constraints, result);
}

TEST_CASE("solve: meshes and targets at the ends of the supported range", "[solve]") {
  // Coordinates up to 1e25, meshes down to 1e-25, so target-to-mesh ratios of up to 1e50.
  const Example e = load("wavy_disk.ply");
  const int a = nearest(e.tutte, 0.3, 0.0), b = nearest(e.tutte, -0.3, 0.1);
  for (const auto& [mesh_scale, target_scale] : std::vector<std::pair<double, double>>{
           {1e24, 1e24}, {1e-24, 1e-24}, {1e-24, 1e24}, {1e24, 1e-24}}) {
    INFO("mesh scale " << mesh_scale << ", target scale " << target_scale);
    Example scaled = e;
    scaled.data.V *= mesh_scale;
    const ConstraintMap constraints{{a, {0.2 * target_scale, 0.1 * target_scale}},
                                    {b, {-0.3 * target_scale, 0.2 * target_scale}}};
    const Result result = solve(scaled.data.V, scaled.data.F, constraints);
    require_certified(scaled, constraints, result);
  }
}

TEST_CASE("solve: a tiny mesh with no constraint or one is laid out at its own scale", "[solve]") {
  // The Tutte circle has radius 1 wherever the mesh is; scaled down in place to a 1e-16 mesh, its
  // layout kept no bits and its boundary points coincided (an InputError from the scaffold).
  // The SD energy does not change when mesh and layout are scaled alike: the energy at scale 1.
  const Example e = load("wavy_disk.ply");
  const int a = nearest(e.tutte, 0.3, 0.0);
  const double unit_energy = solve(e.data.V, e.data.F, ConstraintMap{}).energy;
  for (const double scale : {1e-8, 1e-16, 1e-24}) {
    INFO("mesh scale " << scale);
    Example scaled = e;
    scaled.data.V *= scale;
    for (const ConstraintMap& constraints : {ConstraintMap{}, ConstraintMap{{a, {2 * scale, -3 * scale}}}}) {
      INFO(constraints.size() << " constraint(s)");
      const Result result = solve(scaled.data.V, scaled.data.F, constraints);
      require_certified(scaled, constraints, result);
      CHECK(result.energy == Approx(unit_energy).epsilon(1e-3));
    }
  }
}

TEST_CASE("solve: a stage that cannot go on gives a failed Result, not an InputError", "[solve]") {
  // A fan whose rings shrink from 1 to 1e-20 toward the constrained vertex 0 passes every input
  // check, but placed at the targets its innermost boundary vertex rounds onto vertex 0's target.
  Eigen::MatrixXd V(11, 3);
  V.row(0) << 0, 0, 0;
  for (int k = 0; k < 5; ++k) {
    const double r = std::pow(1e-5, k);
    V.row(1 + 2 * k) << r, 0, 0;
    V.row(2 + 2 * k) << 0.5 * r, 0.8660254037844386 * r, 0;
  }
  Eigen::MatrixXi F(9, 3);
  F << 0, 9, 10, 3, 1, 2, 3, 2, 4, 5, 3, 4, 5, 4, 6, 7, 5, 6, 7, 6, 8, 9, 7, 8, 9, 8, 10;
  REQUIRE(validate_disk_mesh(V, F).empty());
  const ConstraintMap constraints{{0, {0, 0}}, {1, {1, 0}}, {2, {0, 1}}};
  Result result;
  REQUIRE_NOTHROW(result = solve(V, F, constraints));
  CHECK_FALSE(result.success);
  CHECK_THAT(result.message, Catch::StartsWith("stopped, a stage could not go on: layout boundary is not simple"));
  CHECK(result.uv.rows() == V.rows());
  CHECK_FALSE(result.certificate.success());
}

TEST_CASE("solve: the three entry points agree and runs are deterministic", "[solve]") {
  const Example e = load("saddle.obj");
  const ConstraintMap constraints{{0, {0, 0}}, {36, {1, 0}}, {1368, {1, 1}}, {684, {0.8, 0.2}}};
  const Result first = solve(e.data.V, e.data.F, constraints);
  const Result second = solve(e.data.V, e.data.F, constraints);
  REQUIRE(first.success);
  CHECK(first.uv == second.uv);  // bit for bit

  Eigen::VectorXi b(constraints.size());
  Eigen::MatrixX2d bc(constraints.size(), 2);
  int j = 0;
  for (const auto& [v, target] : constraints) b(j) = v, bc.row(j++) = target.transpose();
  CHECK(solve(e.data.V, e.data.F, b, bc).uv == first.uv);

  Mesh mesh = build_mesh(e.data.V, e.data.F);
  const Result on_mesh = solve(mesh, constraints);
  CHECK(on_mesh.uv == first.uv);
  CHECK(texcoords(mesh) == first.uv);

  // A mesh whose texture coordinates the caller released gets them back, with the result.
  mesh.release_vertex_texcoords2D();
  REQUIRE_FALSE(mesh.has_vertex_texcoords2D());
  CHECK(solve(mesh, constraints).uv == first.uv);
  CHECK(texcoords(mesh) == first.uv);
}

TEST_CASE("solve: warnings about the input reach the Result", "[solve]") {
  const Example e = load("saddle.obj");
  Eigen::MatrixXd V(e.data.V.rows() + 1, 3);
  V << e.data.V, Eigen::RowVector3d(5, 5, 5);  // a vertex of no face
  const Result result = solve(V, e.data.F, ConstraintMap{});
  REQUIRE(result.success);
  REQUIRE(result.warnings.size() == 1);
  CHECK_THAT(result.warnings[0], Catch::Contains("1 vertex(es) belong to no face (first: vertex " + std::to_string(V.rows() - 1)));
  CHECK(result.uv.row(V.rows() - 1) == Eigen::RowVector2d(0, 0));
  CHECK(solve(e.data.V, e.data.F, ConstraintMap{}).warnings.empty());
}

TEST_CASE("solve: a mesh with deleted elements not garbage-collected is refused, not guessed at", "[solve]") {
  const Example e = load("saddle.obj");
  Mesh mesh = build_mesh(e.data.V, e.data.F);
  mesh.request_vertex_status();
  mesh.request_edge_status();
  mesh.request_face_status();
  mesh.delete_face(mesh.face_handle(0), false);
  REQUIRE_THROWS_WITH(solve(mesh, ConstraintMap{}), Catch::Contains("the mesh has deleted elements (0 vertices, 1 faces)") &&
                                                       Catch::Contains("garbage_collection()"));
  mesh.garbage_collection();
  CHECK(solve(mesh, ConstraintMap{}).success);
}

TEST_CASE("solve: bad input is an InputError, not an attempt", "[solve]") {
  const Example e = load("saddle.obj");
  // Face 0 of the saddle grid is (0, 1, 38): constrain its corners clockwise.
  const ConstraintMap clockwise{{e.data.F(0, 0), {0, 0}}, {e.data.F(0, 1), {0, 1}}, {e.data.F(0, 2), {1, 0}}};
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, clockwise), Catch::Contains("face 0") && Catch::Contains("clockwise"));
  const ConstraintMap out_of_range{{static_cast<int>(e.data.V.rows()), {0, 0}}};
  REQUIRE_THROWS_AS(solve(e.data.V, e.data.F, out_of_range), InputError);
  Eigen::VectorXi b(3);
  b << 3, 7, 3;
  Eigen::MatrixX2d bc(3, 2);
  bc << 0, 0, 0.5, 0.5, 1, 1;
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, b, bc),
                      Catch::Contains("vertex 3 is constrained twice, to different targets: rows 0 and 2 of b and bc"));
  bc << std::nan(""), 0, 0.5, 0.5, std::nan(""), 0;  // NaN targets are not "two different targets"
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, b, bc), Catch::Contains("row 0 of bc (the target of vertex 3) is not finite"));
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, b, Eigen::MatrixX2d(2, 2)),
                      Catch::Contains("b has 3 entries but bc has 2 rows"));
  // The same target twice is one constraint.
  bc << 0, 0, 0.5, 0.5, 0, 0;
  const Result repeated = solve(e.data.V, e.data.F, b, bc);
  const Result once = solve(e.data.V, e.data.F, ConstraintMap{{3, {0, 0}}, {7, {0.5, 0.5}}});
  CHECK(repeated.success);
  CHECK(repeated.uv == once.uv);
  // Options whose size alone would exhaust time or memory before any deadline is looked at.
  const ConstraintMap one{{0, {0, 0}}};
  Options huge;
  huge.pull_path_steps = 10000000;
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, one, huge), Catch::Contains("pull_path_steps must be at most 1000"));
  huge = Options{};
  huge.pull_handle_rings = 1001;
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, one, huge), Catch::Contains("pull_handle_rings must be 0 to 1000"));
  huge.pull_handle_rings = -1;
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, one, huge), Catch::Contains("pull_handle_rings must be 0 to 1000"));
  huge = Options{};
  huge.scaffold.box_scale = 1e300;
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, one, huge), Catch::Contains("box_scale must be in [1.001, 1e6]"));
  huge = Options{};
  huge.scaffold.samples_per_side = 1 << 30;
  REQUIRE_THROWS_WITH(solve(e.data.V, e.data.F, one, huge), Catch::Contains("samples_per_side must be in [2, 10000]"));

  // Every option is checked up front and named as written, also those of stages this input would
  // not reach (one constraint: no flip removal, no remeshing).
  auto refused = [&](const std::function<void(Options&)>& set, const std::string& message) {
    Options o;
    set(o);
    INFO(message);
    CHECK_THROWS_WITH(solve(e.data.V, e.data.F, one, o), Catch::StartsWith(message));
  };
  refused([](Options& o) { o.flips.momentum = 1; }, "Options::flips.momentum must be in [0, 1), got 1");
  refused([](Options& o) { o.remesh.growth = 0.5; }, "Options::remesh.growth must be finite and >= 1, got 0.5");
  refused([](Options& o) { o.sd.scaffold_weight = std::nan(""); }, "Options::sd.scaffold_weight must be finite and >= 0, got nan");
  refused([](Options& o) { o.sd.scaffold.rho = -1e-7; }, "Options::sd.scaffold.rho must be > 0 (infinity = no refinement), got -1e-07");
  refused([](Options& o) { o.scaffold.rho = -1; }, "Options::scaffold.rho must be > 0");
  refused([](Options& o) { o.sd.method = static_cast<SdMethod>(7); }, "Options::sd.method must be ProjectedNewton, Slim or Hybrid, got 7");
  refused([](Options& o) { o.pull_methods = {SdMethod::Hybrid, static_cast<SdMethod>(-1)}; },
          "Options::pull_methods[1] must be ProjectedNewton, Slim or Hybrid, got -1");
  refused([](Options& o) { o.init.scaf_iterations = -2; }, "Options::init.scaf_iterations must be -1 (to convergence) or more, got -2");
  refused([](Options& o) { o.init.tutte.weights = static_cast<TutteWeights>(5); }, "Options::init.tutte.weights must be Uniform or MeanValue");
  refused([](Options& o) { o.similarity.min_relative_scale = -0.5; }, "Options::similarity.min_relative_scale must be finite and >= 0, got -0.5");
  refused([](Options& o) { o.scaffold.box_scale = 1.0000001; }, "Options::scaffold.box_scale must be in [1.001, 1e6], got 1.0000001");
  refused([](Options& o) { o.remesh_stall_rounds = -1; }, "Options::remesh_stall_rounds must be 0 (never) or more, got -1");
  refused([](Options& o) { o.max_pull_iterations = 0; }, "Options::max_pull_iterations must be 1 or more, got 0");
  refused([](Options& o) { o.sd.relative_tolerance = std::nan(""); }, "Options::sd.relative_tolerance must be finite and >= 0");
}

TEST_CASE("solve: a boundary constrained to a pentagram fails, and the message says where it crosses itself", "[solve]") {
  // A fan of five triangles around a free centre, its rim constrained to the five points of a
  // pentagram in turn: every triangle stays counter-clockwise around the centre, but the rim winds
  // twice around it, so the layout covers the centre twice without a single flipped face of P.
  Eigen::MatrixXd V(6, 3);
  Eigen::MatrixXi F(5, 3);
  ConstraintMap star;
  V.row(0).setZero();
  for (int i = 0; i < 5; ++i) {
    const double rim = 2 * std::acos(-1.0) * i / 5, point = 2 * rim;
    V.row(1 + i) << std::cos(rim), std::sin(rim), 0;
    F.row(i) << 0, 1 + i, 1 + (i + 1) % 5;
    star[1 + i] = Eigen::Vector2d(std::cos(point), std::sin(point));
  }
  const Result result = solve(V, F, star);
  INFO(result.message);
  REQUIRE_FALSE(result.success);
  const Certificate c = verify(V, F, result.uv, star);
  CHECK(c.flipped + c.degenerate == 0);
  REQUIRE(c.boundary_intersections == 5);  // each rim edge crosses the two that are not its neighbours
  const int* e = c.first_intersection;
  CHECK_THAT(result.message, Catch::Contains("0 of the mesh"));
  CHECK_THAT(result.message, Catch::Contains("P's boundary crosses itself: 5 pair(s) of boundary edges, first " +
                                             std::to_string(e[0]) + "-" + std::to_string(e[1]) + " and " +
                                             std::to_string(e[2]) + "-" + std::to_string(e[3])));
}

TEST_CASE("solve: time limit and progress", "[solve]") {
  const Example e = load("bumpy_square.obj");
  const ConstraintMap constraints = swapped_pair(e);

  Options options;
  std::vector<Progress> calls;
  options.progress = [&](const Progress& p) { calls.push_back(p); };
  const Result full = solve(e.data.V, e.data.F, constraints, options);
  REQUIRE(!calls.empty());
  for (const Progress& p : calls) {
    CHECK(!p.stage.empty());
    CHECK(p.fraction >= 0);
    CHECK(p.fraction <= 1);
  }
  CHECK(calls.front().stage == "init");
  CHECK(calls.back().stage == "sd_optimizer");
  require_progress_names_stages(calls, full);

  options.progress = nullptr;
  options.time_limit_s = 0.05;
  const auto start = std::chrono::steady_clock::now();
  const Result limited = solve(e.data.V, e.data.F, constraints, options);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(elapsed < options.time_limit_s + 1.0);
  // Whatever it returns, success is only claimed for a certified layout.
  CHECK(limited.success == verify(e.data.V, e.data.F, limited.uv, constraints).success());
  CHECK(limited.uv.rows() == e.data.V.rows());

  // A budget past the clock's range is no limit (it used to overflow into an expired deadline).
  for (const double huge : {1e10, 1e308, std::numeric_limits<double>::infinity()}) {
    options.time_limit_s = huge;
    const Result unlimited = solve(e.data.V, e.data.F, constraints, options);
    CHECK(unlimited.success == full.success);
    CHECK(unlimited.uv == full.uv);
  }
  for (const double bad : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    options.time_limit_s = bad;
    CHECK_THROWS_WITH(solve(e.data.V, e.data.F, constraints, options), Catch::Contains("time_limit_s"));
  }
}

TEST_CASE("solve: a stop request ends the solve with the best layout so far", "[solve]") {
  // No layout exists, so every attempt is made unless something stops the solve.
  const Example e = load("saddle.obj");
  const ConstraintMap mirrored = mirrored_link(e);
  using Clock = std::chrono::steady_clock;

  SECTION("requested midway, from the progress callback, on any of solve()'s threads") {
    std::atomic<bool> stop{false};
    Clock::time_point requested{};
    int last_attempt = 0, most_attempts = 0;
    Options options;
    options.stop_requested = &stop;
    options.progress = [&](const Progress& p) {
      last_attempt = p.attempt, most_attempts = p.attempts;
      if (p.attempt >= 3 && p.stage == "pull" && !stop) requested = Clock::now(), stop = true;
    };
    const Result result = solve(e.data.V, e.data.F, mirrored, options);
    const double after = std::chrono::duration<double>(Clock::now() - requested).count();
    REQUIRE(stop);
    CHECK(after < 1.0);
    CHECK(last_attempt < most_attempts);  // it did not go on to the last attempt
    CHECK(!result.success);
    CHECK(result.interruption == Interruption::stop_request);
    CHECK_THAT(result.message, Catch::StartsWith("stopped on request: "));
    CHECK_THAT(result.message, Catch::Contains("flipped or degenerate"));
    REQUIRE(result.uv.rows() == e.data.V.rows());
    CHECK(result.uv.allFinite());
    const Certificate c = verify(e.data.V, e.data.F, result.uv, mirrored);
    CHECK(!c.success());
    CHECK(result.certificate.flipped == c.flipped);
  }

  SECTION("never requested, but a time limit: the best layout so far, the limit named") {
    int last_attempt = 0, most_attempts = 0;
    Options options;
    options.time_limit_s = 0.1;
    options.progress = [&](const Progress& p) { last_attempt = p.attempt, most_attempts = p.attempts; };
    const Result result = solve(e.data.V, e.data.F, mirrored, options);
    REQUIRE(last_attempt < most_attempts);  // the limit came before the last attempt
    CHECK(!result.success);
    CHECK(result.interruption == Interruption::time_limit);
    CHECK_THAT(result.message, Catch::StartsWith("time limit reached: "));
    CHECK(result.uv.allFinite());
  }

  SECTION("requested before the call: the initial layout, and no attempt") {
    const std::atomic<bool> stop{true};
    Options options;
    options.stop_requested = &stop;
    const Result result = solve(e.data.V, e.data.F, mirrored, options);
    CHECK(!result.success);
    CHECK(result.interruption == Interruption::stop_request);
    CHECK_THAT(result.message, Catch::StartsWith("stopped on request"));
    REQUIRE(!result.stages.empty());
    CHECK(result.stages.front().stage == "init");
    CHECK(std::none_of(result.stages.begin(), result.stages.end(),
                       [](const StageStats& s) { return s.stage == "pull"; }));
    REQUIRE(result.uv.rows() == e.data.V.rows());
    CHECK(result.uv.allFinite());
  }

  SECTION("never requested: the same bits as without it") {
    const Example b = load("bumpy_square.obj");
    const ConstraintMap swapped = swapped_pair(b);
    const std::atomic<bool> stop{false};
    Options options;
    const Result plain = solve(b.data.V, b.data.F, swapped, options);
    options.stop_requested = &stop;
    const Result watched = solve(b.data.V, b.data.F, swapped, options);
    require_certified(b, swapped, watched);
    CHECK(watched.uv == plain.uv);
    CHECK(watched.message == plain.message);
    CHECK(watched.interruption == Interruption::none);
  }

  SECTION("requested while a success is compared with other routes': certified, the stop named") {
    const ConstraintMap scattered = saddle_scattered(e);
    std::atomic<bool> stop{false};
    bool optimized = false, compared = false;
    Options options;
    options.compare_routes_above = 1e-9;  // every success is compared
    options.stop_requested = &stop;
    options.progress = [&](const Progress& p) {
      if (p.stage == "sd_optimizer") optimized = true;
      else if (optimized && p.stage == "pull") compared = true, stop = true;
    };
    const Result result = solve(e.data.V, e.data.F, scattered, options);
    REQUIRE(compared);
    require_certified(e, scattered, result);
    CHECK(result.interruption == Interruption::stop_request);
    CHECK_THAT(result.message, Catch::StartsWith("stopped on request while comparing other routes' layouts; certified"));
  }

  SECTION("requested as step 7 ends, before a comparison that was due: certified, the skip named") {
    const ConstraintMap scattered = saddle_scattered(e);
    std::atomic<bool> stop{false};
    Options options;
    options.compare_routes_above = 1e-9;  // every success is compared
    options.stop_requested = &stop;
    options.progress = [&](const Progress& p) {
      if (p.stage == "sd_optimizer" && p.fraction == 1) stop = true;
    };
    const Result result = solve(e.data.V, e.data.F, scattered, options);
    REQUIRE(stop);
    require_certified(e, scattered, result);
    CHECK(result.interruption == Interruption::stop_request);
    CHECK_THAT(result.message, Catch::StartsWith("stopped on request before comparing other routes' layouts; certified"));
    REQUIRE(!result.stages.empty());
    CHECK(result.stages.back().stage == "sd_optimizer");  // no compared attempt after it
  }

  SECTION("requested during step 7: the certified layout, with the stop named") {
    const Example b = load("bumpy_square.obj");
    const ConstraintMap swapped = swapped_pair(b);
    std::atomic<bool> stop{false};
    Options options;
    options.stop_requested = &stop;
    options.progress = [&](const Progress& p) {
      if (p.stage == "sd_optimizer") stop = true;
    };
    const Result result = solve(b.data.V, b.data.F, swapped, options);
    require_certified(b, swapped, result);
    CHECK(result.interruption == Interruption::stop_request);
    CHECK_THAT(result.message, Catch::StartsWith("stopped on request before distortion optimization; certified") ||
                                   Catch::StartsWith("stopped on request during distortion optimization; certified"));
  }
}
