// solve(): the pipeline (the table in README.md), step by step.
#include <injective_param/injective_param.hpp>
#include <injective_param/pull_path.hpp>

#include <injective_param/detail/sparse_cholesky.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <system_error>
#include <thread>

namespace injective_param {
namespace {

// Rest shape of scaffold faces: the face as it is when positively oriented (so a fresh scaffold
// starts at zero distortion), otherwise an equilateral triangle of the same mean edge length
// (a remeshed scaffold in a flipped layout has no meaningful shape of its own).
RestShape scaffold_rest_shape(const Eigen::MatrixX2d& X, const Eigen::MatrixXi& faces) {
  RestShape rest = rest_shape(X, faces);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::RowVector2d a = X.row(faces(f, 0)), b = X.row(faces(f, 1)), c = X.row(faces(f, 2));
    const Eigen::RowVector2d e1 = b - a, e2 = c - a;
    const double twice_area = e1.x() * e2.y() - e1.y() * e2.x();
    const double mean_edge = ((b - a).norm() + (c - b).norm() + (a - c).norm()) / 3;
    if (twice_area > 1e-3 * mean_edge * mean_edge) continue;
    Eigen::Matrix2d edges;
    edges << mean_edge, 0.5 * mean_edge, 0.0, 0.5 * std::sqrt(3.0) * mean_edge;
    rest.inverse_edges[f] = edges.inverse();
    rest.area(f) = 0.25 * std::sqrt(3.0) * mean_edge * mean_edge;
  }
  return rest;
}

// Constrained vertices that are a corner of a face in `bad_faces`, in increasing order.
std::vector<int> constrained_corners(const Eigen::MatrixXi& F, const std::vector<int>& bad_faces,
                                     const ConstraintMap& constraints) {
  std::vector<int> corners;
  for (int f : bad_faces)
    for (int c = 0; c < 3; ++c)
      if (constraints.count(F(f, c))) corners.push_back(F(f, c));
  std::sort(corners.begin(), corners.end());
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  return corners;
}

// "12 triangle(s) of P ∪ S flipped or degenerate (3 of the mesh, first face 17, all 3 in the fans
// of constrained vertices 4, 9; 9 of the scaffold); P's boundary crosses itself: ...". union_bad
// is the exact count the flip-removal loop already has for P ∪ S; bad = P's non-positive faces,
// folded = their constrained corners (constrained_corners). Whether the boundary crosses itself is
// the certificate's to say: scaffold flips may only be a tangle, and a fold of P at its boundary
// can cross the boundary with no scaffold flip.
std::string describe_flips(int union_bad, const Eigen::MatrixXi& F, const std::vector<int>& bad,
                           const std::vector<int>& folded, const ConstraintMap& constraints,
                           const Certificate& certificate) {
  const int mesh_bad = static_cast<int>(bad.size());
  std::ostringstream s;
  s << union_bad << " triangle(s) of P ∪ S flipped or degenerate (" << mesh_bad << " of the mesh";
  if (mesh_bad > 0) {
    s << ", first face " << bad.front();
    if (!folded.empty()) {
      const auto in_fans = std::count_if(bad.begin(), bad.end(), [&](int f) {
        return constraints.count(F(f, 0)) || constraints.count(F(f, 1)) || constraints.count(F(f, 2));
      });
      s << ", " << (in_fans == mesh_bad ? "all " : "") << in_fans << " in the fans of constrained vertices ";
      constexpr std::size_t listed = 10;
      for (std::size_t i = 0; i < std::min(listed, folded.size()); ++i) s << (i ? ", " : "") << folded[i];
      if (folded.size() > listed) s << " and " << folded.size() - listed << " more";
    }
  }
  const int scaffold_bad = union_bad - mesh_bad;
  if (scaffold_bad > 0) s << "; " << scaffold_bad << " of the scaffold)";
  else s << "; none of the scaffold)";
  if (certificate.boundary_intersections > 0) {
    const int* e = certificate.first_intersection;
    s << "; P's boundary crosses itself: " << certificate.boundary_intersections
      << " pair(s) of boundary edges, first " << e[0] << "-" << e[1] << " and " << e[2] << "-" << e[3];
  }
  return s.str();
}

struct Pipeline {
  const Eigen::MatrixXd& V;
  const Eigen::MatrixXi& F;
  const ConstraintMap& constraints;
  const Options& options;
  StageControl control;
  Result result;
  RestShape mesh_rest;             // P's faces in 3D, the same for every round
  std::vector<int> boundary_loop;  // P's boundary, counter-clockwise
  int attempt = 1;                 // Progress::attempt
  StageStats step7;                // step 7 of the layout constrain() returned certified
  bool comparison_cut_short = false;  // the deadline or a stop request ended optimize_and_compare's
                                      // comparison before its last attempt was taken, or in one
  bool comparison_skipped = false;  // ... or kept it from starting
  bool progress_threw = false;     // Options::progress threw: its exception is the caller's

  void record(StageStats stats) {
    result.stages.push_back(std::move(stats));
  }

  // Whether the deadline or a stop request (or its prediction) ended one of `stages` early.
  static bool any_stopped_by_time(const std::vector<StageStats>& stages) {
    return std::any_of(stages.begin(), stages.end(), [](const StageStats& stage) { return stage.stopped_by_time; });
  }

  // work() with its progress reported within share `part` of `parts` equal shares of its stage, so
  // that a stage run in parts (flip removal's and remeshing's rounds, a pull's legs) never reports
  // going back.
  template <class Work>
  StageStats in_share(int part, int parts, Work work) {
    struct Restore {
      StageControl& control;
      std::function<void(const std::string&, double)> whole;
      ~Restore() { control.progress = std::move(whole); }
    } restore{control, control.progress};
    if (restore.whole)
      control.progress = [&whole = restore.whole, part, parts](const std::string& stage, double fraction) {
        whole(stage, (part + fraction) / parts);
      };
    return work();
  }

  // Stops with the layout as it is; a layout that is not certified is never called a success.
  // union_flips_left > 0: the flips of P ∪ S the last stage left, described after the message.
  Result finish(const Eigen::MatrixX2d& UV, std::string message, StageControl::Clock::time_point start,
                int union_flips_left = 0) {
    result.uv = UV;
    // A vertex of no face is outside the problem, yet the similarity of step 2 moved it with
    // the rest: put it at (0, 0), as validation's warning tells the user.
    const std::vector<bool> referenced = vertices_in_faces(F, static_cast<int>(V.rows()));
    for (Eigen::Index v = 0; v < V.rows(); ++v)
      if (!referenced[v]) result.uv.row(v).setZero();
    result.certificate = verify(V, F, result.uv, constraints);
    result.energy = result.certificate.sd_energy;
    result.success = result.certificate.success();
    std::vector<int> bad;
    if (result.certificate.flipped + result.certificate.degenerate > 0) bad = nonpositive_triangles(F, result.uv);
    result.folded_constraints = constrained_corners(F, bad, constraints);
    if (union_flips_left > 0)
      message += ": " + describe_flips(union_flips_left, F, bad, result.folded_constraints, constraints,
                                           result.certificate);
    if (!result.success && message.empty()) message = "the layout is not certified: " + result.certificate.summary();
    result.message = result.success ? (message.empty() ? "certified: " : message + "; certified: ") +
                                          result.certificate.summary()
                                    : message;
    result.seconds = seconds_since(start);
    return std::move(result);
  }

  // No deadline interrupts an exact verify, and up to four follow the last stop: flip removal's
  // last count, the check of P alone, the certificate and, on failure, the list of P's flipped
  // faces. The stages therefore stop that much earlier than the user's time limit (timed on P0:
  // the ones that follow see P, or P ∪ S with its small scaffold, in some other layout).
  void reserve_time_for_verifying(const Eigen::MatrixX2d& P0) {
    if (control.deadline == StageControl::Clock::time_point::max()) return;
    const auto t = StageControl::Clock::now();
    verify(F, P0);
    control.deadline -= 4 * (StageControl::Clock::now() - t);
  }

  // Progress::attempts: the jump and every pull that constrain() can make from one P0, for each P0
  // (the first and the restarts'). Farthest first needs two constrained vertices to make groups of.
  // Without constraints too: a P0 with flips (rounding in the Tutte solve) takes the same path.
  int most_attempts() const {
    const std::size_t routes = 1 + takes(Route::farthest_first) + takes(Route::turning) + takes(Route::handles);
    const std::size_t pulls = options.pull_methods.size() * routes * options.pull_strengths.size();
    return static_cast<int>((1 + pulls) * (1 + options.restart_inits.size()));
  }

  std::vector<int> constrained_vertices() const {
    std::vector<int> constrained;
    for (const auto& [v, target] : constraints) constrained.push_back(v);
    return constrained;
  }

  std::vector<int> fixed_vertices(const Scaffold& S) const {
    std::vector<int> fixed = constrained_vertices();
    fixed.insert(fixed.end(), S.box_vertices.begin(), S.box_vertices.end());
    return fixed;
  }

  // P ∪ S as one triangulation: its positions, faces and rest shapes (P's from 3D, S's as laid out).
  void join(const Eigen::MatrixX2d& P, const Scaffold& S, Eigen::MatrixX2d& W, Eigen::MatrixXi& union_F,
            RestShape& rest) const {
    W = union_positions(P, S);
    union_F = union_faces(F, S);
    rest = concatenate(mesh_rest, scaffold_rest_shape(W, S.faces));
  }

  void move_onto_targets(Eigen::MatrixX2d& W) const {
    for (const auto& [v, target] : constraints) W.row(v) = target.transpose();
  }

  // Steps 5–6 from the union layout W: flip removal, then up to `max_rounds` rounds of scaffold
  // remeshing + flip removal while flips remain, until remesh_stall_rounds in a row leave no fewer.
  // Returns the flips left (0 once P is injective: a tangled scaffold around a P with a simple
  // boundary is done, step 7 builds its own).
  int remove_flips_with_remeshing(Eigen::MatrixX2d& W, Scaffold& S, Eigen::MatrixXi& union_F, RestShape& rest,
                                  int flips, int max_rounds) {
    const int n = static_cast<int>(V.rows());
    // remesh_scaffold keeps the box vertices' ids, so this set holds for every round.
    const std::vector<int> fixed = fixed_vertices(S);
    // The Winslow untangling moves P's vertices, which remeshing leaves where they are: it gets
    // one go, in the first round, instead of costing as much again in every round.
    FlipRemovalOptions later_rounds = options.flips;
    later_rounds.winslow_rounds = 0;
    int fewest = std::numeric_limits<int>::max(), stalled = 0;
    for (int round = 0; flips > 0; ++round) {
      StageStats removal = in_share(round, max_rounds + 1, [&] {
        control.report("flip_removal", 0);
        return remove_flips(union_F, rest, W, fixed, round == 0 ? options.flips : later_rounds, control);
      });
      flips = removal.flips_after;
      record(std::move(removal));
      if (flips > 0 && verify(F, W.topRows(n)).injective) flips = 0;
      stalled = flips < fewest ? 0 : stalled + 1;
      fewest = std::min(fewest, flips);
      const bool stalled_out = options.remesh_stall_rounds > 0 && stalled >= options.remesh_stall_rounds;
      if (flips == 0 || round >= max_rounds || stalled_out || control.expired()) break;

      Eigen::MatrixX2d P = W.topRows(n);
      S.points = W.bottomRows(W.rows() - n);
      // Round r remeshes after flip removal's round r: at most max_rounds of them.
      record(in_share(round, max_rounds, [&] { return remesh_scaffold(P, S, options.remesh, control); }));
      ++result.remesh_rounds;
      join(P, S, W, union_F, rest);
    }
    return flips;
  }

  // SD options for P0 and the pulls. Which folds a case ends with is chaotic in the path to it,
  // and the inexact Newton steps of SdOptions::pcg_iterations change that path: with them in the
  // pulls too, 5 of the 260 benchmark cases up to 5k vertices were lost and none gained (for a
  // third less pull time); in the init alone, 4 lost. At scale they do not even save time: a pull
  // re-weights its objective every iteration and CG on the old factor seldom converges (scaling
  // L4, 72k vertices: pull 38 s against 33, the same 36 iterations). Step 7 starts from a
  // certified layout and only lowers the energy, so it keeps them.
  SdOptions exact_newton() const {
    SdOptions sd = options.sd;
    sd.pcg_iterations = 0;
    return sd;
  }

  // The routes of step 5', tried in this order while flips remain.
  enum class Route {
    straight,        // every constrained vertex straight to its target
    farthest_first,  // the farthest constrained vertices first, the others join in groups
    turning,         // along PullPath's as-rigid-as-possible paths
    handles,         // each constrained vertex with its rings carried along as a rigid handle
  };

  // Whether `route` has waypoints (see below), and so pulls of its own: the straight pulls always
  // do; farthest first needs two constrained vertices to make groups of.
  bool takes(Route route) const {
    if (route == Route::farthest_first) return constraints.size() > 1 && options.pull_groups > 1;
    if (route == Route::turning) return options.pull_path_steps > 1;
    if (route == Route::handles) return options.pull_handle_rings > 0;
    return true;
  }

  // The intermediate goals on the way from P to the targets along `route`: none for straight, and
  // none when the route takes no pulls of its own (takes()).
  // Farthest first: each goal holds the farthest part of the constrained vertices at their
  // targets and leaves the others free, so that the mesh carries them along instead of holding
  // shut the gaps that the long-travelling vertices must pass through.
  std::vector<ConstraintMap> waypoints(const Eigen::MatrixX2d& P, Route route) const {
    std::vector<ConstraintMap> goals;
    if (!takes(route)) return goals;
    if (route == Route::farthest_first) {
      std::vector<std::pair<double, int>> by_distance;  // (-distance, vertex): farthest first, ties by id
      for (const auto& [v, target] : constraints) by_distance.emplace_back(-(P.row(v).transpose() - target).norm(), v);
      std::sort(by_distance.begin(), by_distance.end());
      const std::size_t k = by_distance.size();
      const std::size_t groups = std::min(static_cast<std::size_t>(options.pull_groups), k);  // >= 1 vertex each
      for (std::size_t group = 1, previous = 0; group < groups; ++group) {
        const std::size_t count = (k * group + groups - 1) / groups;
        if (count == previous || count == k) continue;
        ConstraintMap& goal = goals.emplace_back();
        for (std::size_t j = 0; j < count; ++j) goal.emplace(by_distance[j].second, constraints.at(by_distance[j].second));
        previous = count;
      }
    } else if (route == Route::handles) {
      // Handles: the constrained vertices at their targets, and the vertices within
      // pull_handle_rings rings of one (of one only: those between two stay free) at their
      // offsets from it in P, then the last leg pulls the constrained vertices alone.
      // Why: pulled alone, a vertex runs ahead of its fan (the plane's elastic response to a point
      // force is singular at the point) and leaves it drawn out behind into a spike of long
      // edges. An edge stays straight, so a spike walls off the way of any vertex whose target is
      // beyond it (held-out bear_bis-patch1.dense.1: with the other 76 constraints met, pulling
      // the last one home stalls 0.04 of an edge short, pressed against a bundle of such edges
      // with its target on the far side). A handle keeps the fan's shape on the way.
      const int n = static_cast<int>(P.rows());
      const std::vector<std::vector<int>> fans = faces_around_vertices(F, n);
      std::vector<int> owner(n, -1);  // the constrained vertex whose handle holds it; -2: more than one
      std::vector<int> reached_from(n, -1);
      for (const auto& [v, target] : constraints) {
        std::vector<int> ring{v};
        reached_from[v] = v;
        for (int r = 0; r < options.pull_handle_rings && !ring.empty(); ++r) {
          std::vector<int> next;
          for (int u : ring)
            for (int f : fans[u])
              for (int c = 0; c < 3; ++c)
                if (const int w = F(f, c); reached_from[w] != v) {
                  reached_from[w] = v, next.push_back(w);
                  owner[w] = owner[w] == -1 ? v : -2;
                }
          ring.swap(next);
        }
      }
      ConstraintMap& goal = goals.emplace_back(constraints);
      for (int w = 0; w < n; ++w)
        if (owner[w] >= 0 && !constraints.count(w))
          goal.emplace(w, constraints.at(owner[w]) + (P.row(w) - P.row(owner[w])).transpose());
    } else if (route == Route::turning) {
      std::vector<Eigen::Vector2d> from, to;
      for (const auto& [v, target] : constraints) from.push_back(P.row(v).transpose()), to.push_back(target);
      const PullPath path(from, to);
      for (int step = 1; step < options.pull_path_steps; ++step) {
        const std::vector<Eigen::Vector2d> x = path.at(static_cast<double>(step) / options.pull_path_steps);
        ConstraintMap& goal = goals.emplace_back();
        std::size_t j = 0;
        for (const auto& [v, target] : constraints) goal.emplace(v, x[j++]);
      }
    }
    return goals;
  }

  // Step 5': from the fitted P0, SCAF with the constrained vertices free but pulled toward their
  // targets (pull_to_targets) drags them there through injective layouts only, by way of the
  // waypoints `goals`, each held loosely (a twentieth of an edge); the remaining distance is then
  // closed exactly and the few flips that makes are removed as in steps 5–6.
  // Only the constrained vertices are pulled. Pulling every vertex as well, toward P plus the
  // biharmonic extension of the displacements (weight 0.1–10 times a constrained vertex's, spread
  // over all), stalls the straight pulls on that extension's folds, and only later routes certify:
  // scaling L2 20–24 s against 2.3, L3 200–290 s against 15. Nor does dragging each constrained
  // vertex's 2- or 5-ring along (targets at their current offsets) shorten the pull: scaling L4,
  // 36 and 54 iterations against 36 (Route::handles drags the 1-ring for another reason). What
  // cuts its steps short is one to five interior triangles 1–7 rings from a pulled vertex (L3),
  // and neither starting the line search at 0.95 of the flip-free bound instead of 0.8 (L4: 37
  // iterations) nor damping the step per vertex near them (hundreds of new flips) gives longer
  // steps.
  int pull_then_snap(Eigen::MatrixX2d P, const std::vector<Eigen::Vector2d>& targets, SdMethod method,
                     double strength, const std::vector<ConstraintMap>& goals, Eigen::MatrixX2d& W, Scaffold& S,
                     Eigen::MatrixXi& union_F, RestShape& rest) {
    double edge_sum = 0;
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int c = 0; c < 3; ++c) edge_sum += (P.row(F(f, c)) - P.row(F(f, (c + 1) % 3))).norm();
    const double mean_edge = edge_sum / (3.0 * static_cast<double>(F.rows()));
    SdOptions pull = exact_newton();
    pull.max_iterations = options.max_pull_iterations;
    pull.method = method;
    SdOptions leg = pull;
    leg.max_iterations = std::max(10, options.max_pull_iterations / (2 * static_cast<int>(goals.size() + 1)));
    const int legs = static_cast<int>(goals.size()) + 1;
    for (int j = 0; j + 1 < legs; ++j) {
      if (control.expired()) break;
      record(in_share(j, legs, [&] { return pull_to_targets(V, F, P, goals[j], strength, 0.05 * mean_edge, leg, control); }));
    }
    record(in_share(legs - 1, legs, [&] { return pull_to_targets(V, F, P, constraints, strength, 1e-3 * mean_edge, pull, control); }));
    S = build_scaffold(P, boundary_loop, targets, options.scaffold);
    join(P, S, W, union_F, rest);
    move_onto_targets(W);
    return remove_flips_with_remeshing(W, S, union_F, rest, count_nonpositive_triangles(union_F, W),
                                       options.max_remesh_rounds);
  }

  // A route's waypoints, made by the first of its pulls to run: the jump never needs them, and
  // a PullPath solves a sparse system per waypoint.
  struct Goals {
    Route route;
    std::once_flag made;
    std::vector<ConstraintMap> goals;
  };
  // One try at the targets from the fitted P0: the jump (steps 5–6 on the moved union; no route)
  // or one pull of step 5'. What it leaves: its flips, its layout of P, and what it did.
  struct Attempt {
    Goals* route = nullptr;  // the pull's; nullptr = the jump
    SdMethod method = SdMethod::ProjectedNewton;
    double strength = 0;
  };
  struct Outcome {
    int flips = 0;
    Eigen::MatrixX2d P;
    std::vector<StageStats> stages;
    int remesh_rounds = 0;
    double step_seconds = 0;  // StageControl::step_seconds as the attempt left it
  };

  // Takes an attempt's stages and remesh rounds into this pipeline's, in attempt order; returns
  // the StageControl::step_seconds it left.
  double absorb(Outcome& out) {
    for (StageStats& stage : out.stages) record(std::move(stage));
    result.remesh_rounds += out.remesh_rounds;
    return out.step_seconds;
  }

  // Steps 2–5' from the unconstrained layout P0, and step 7 once certified. Returns the flips
  // left; `best` and `fewest` follow the attempt with the fewest flips so far, across calls (on 0,
  // best is the certified layout after step 7).
  int constrain(Eigen::MatrixX2d UV, Eigen::MatrixX2d& best, int& fewest) {
    const int n = static_cast<int>(V.rows());

    // 2. similarity_fit: closest rotation, scale and translation of P0 to the targets.
    auto t = StageControl::Clock::now();
    UV = apply(fit_similarity(UV, constraints, options.similarity), UV);
    StageStats fit;
    fit.stage = "similarity_fit";
    fit.seconds = seconds_since(t);
    record(std::move(fit));

    // 3. scaffold between P0's boundary and a box that holds P0 and every target.
    t = StageControl::Clock::now();
    std::vector<Eigen::Vector2d> targets;
    for (const auto& [v, target] : constraints) targets.push_back(target);
    Scaffold S = build_scaffold(UV, boundary_loop, targets, options.scaffold);
    Eigen::MatrixX2d W;
    Eigen::MatrixXi union_F;
    RestShape rest;
    join(UV, S, W, union_F, rest);
    StageStats scaffold;
    scaffold.stage = "scaffold";
    scaffold.seconds = seconds_since(t);
    record(std::move(scaffold));

    // 4. move the constrained vertices onto their targets: this is what creates the flips.
    // A jump, not a smooth move. Moving all of P ∪ S by the biharmonic extension of the
    // displacements (a response of fixed width in the plane, whatever the resolution) folds whole
    // regions where neighbouring displacements cross: on the scaling set 709, 2896 and 11850 flips
    // at L1–L3 against 35 or 36, and 3, 4 and 5 left after flip removal against 0, 6 and 23. Moving
    // in 4–10 increments, with flip removal (and 3–5 SD iterations) after each, stalls at L2 and
    // L3 after 50–60% of the way (at L2 with one constrained vertex's fan folded). Starting
    // instead from the harmonic (uniform-weight) layout with the constrained vertices at their
    // targets and P's boundary on a circle around P0 and the targets: on two benchmark failures
    // more flips to remove (patch-01.fold.1 205 against the move's 46, mushroom.dense.1 314
    // against 122) and about as many left after flip removal and remeshing (37 against 31, 28
    // against 30).
    t = StageControl::Clock::now();
    const Eigen::MatrixX2d P_fitted = UV;
    move_onto_targets(W);
    StageStats move;
    move.stage = "move";
    move.flips_after = count_nonpositive_triangles(union_F, W);
    if (result.flips_after_move < 0) result.flips_after_move = move.flips_after;  // from the first P0
    move.seconds = seconds_since(t);
    record(std::move(move));

    // 5–6, then 5': the jump first; when it leaves folds that projection cannot undo (typically a
    // constrained vertex dragged many rings away from its neighbours), pulls from the fitted P0
    // through injective layouts instead, harder each time, by every route with each step rule of
    // Options::pull_methods in turn.
    Goals routes[4] = {{Route::straight, {}, {}}, {Route::farthest_first, {}, {}}, {Route::turning, {}, {}},
                       {Route::handles, {}, {}}};
    std::vector<Attempt> attempts(1);
    // No flip to remove: the jump certifies, and a pull started beside it would only hold it up
    // (joining a cancelled pull waits for its current Newton step).
    if (move.flips_after > 0)
      for (const SdMethod method : options.pull_methods)
        for (Goals& route : routes) {
          if (!takes(route.route)) continue;  // it would repeat the straight pulls
          for (const double strength : options.pull_strengths) attempts.push_back({&route, method, strength});
        }
    const int first = attempt;
    auto run_one = [&](int i, const StageControl& worker_control) {
      Pipeline worker{V, F, constraints, options, worker_control, {}, mesh_rest, boundary_loop, first + i, {}};
      Outcome out;
      Eigen::MatrixX2d W_i;
      Scaffold S_i;
      Eigen::MatrixXi union_F_i;
      RestShape rest_i;
      const Attempt& a = attempts[i];
      if (!a.route) {
        W_i = W, S_i = S, union_F_i = union_F, rest_i = rest;
        out.flips = worker.remove_flips_with_remeshing(W_i, S_i, union_F_i, rest_i, move.flips_after,
                                                       options.max_remesh_rounds);
      } else {
        std::call_once(a.route->made, [&] { a.route->goals = waypoints(P_fitted, a.route->route); });
        out.flips = worker.pull_then_snap(P_fitted, targets, a.method, a.strength, a.route->goals, W_i, S_i,
                                          union_F_i, rest_i);
      }
      out.P = W_i.topRows(n);
      out.stages = std::move(worker.result.stages);
      out.remesh_rounds = worker.result.remesh_rounds;
      out.step_seconds = worker.control.step_seconds;
      return out;
    };
    int flips = 0, last = 0;
    double step_seconds = control.step_seconds;
    run_in_order(static_cast<int>(attempts.size()), run_one, [&](int i, Outcome& out) {
      step_seconds = absorb(out);
      last = i;
      flips = out.flips;
      if (flips < fewest) fewest = flips, best = std::move(out.P);
      return flips > 0;
    });
    // Written only now: the attempts still running read the control.
    attempt = first + last;
    control.step_seconds = step_seconds;
    if (flips == 0) optimize_and_compare(attempts, last, P_fitted, best, run_one);
    return flips;
  }

  // 7, and a second opinion on a distorted success. Which route a pull takes decides around
  // which constrained vertices the mesh winds, and a certified layout can be wound far tighter
  // than another route's (lion-head-patch2.perturb.1, SD energy after step 7: straight 967,
  // farthest first 17.7, turning 24.2). So step 7 runs here, on the certified layout; when its
  // energy is still above Options::compare_routes_above times the fitted P0's, the first pull of
  // each route and step rule still to come in attempt order runs too (the certifying pair's own
  // later strengths aside), each layout it certifies goes through step 7, and the lowest energy
  // is kept (a tie keeps the earlier). On the ten benchmark cases the gate selects (a575efe):
  // the first version, the first pull of each later route with the certifying step rule, lowered
  // 3; these candidates 2 more (patch-21.fold.1 514 -> 76.5, fandisk-patch2.fold.1 96.3 -> 86.5)
  // for up to 3.4 times the time and at most 9 s more (three_peaks.fold.1 12.6 -> 21.3 s); every
  // later pull, fandisk-patch2.fold.1 to 60.5 but up to 7 times the time. Short of a
  // time limit the result is never more distorted than without the comparison, whose step 7 is
  // the first one here. The gate is on the energy after step 7: before it, a jump's layout is
  // often tens of times P0's and step 7 brings it down to a few times (scaling L1: 11.3 either
  // way, at 2.4 times the time when the gate looked before step 7). The comparison's attempts
  // come after the certified one in attempt order: the bits stay those of a run that makes them
  // one by one.
  template <class RunOne>
  void optimize_and_compare(const std::vector<Attempt>& attempts, int won,
                            const Eigen::MatrixX2d& P_fitted, Eigen::MatrixX2d& best, RunOne& run_one) {
    const std::vector<int> constrained = constrained_vertices();
    auto optimize = [&](Eigen::MatrixX2d& P, const StageControl& c) {
      c.report("sd_optimizer", 0);
      return minimize_symmetric_dirichlet(V, F, P, constrained, options.sd, c);
    };
    step7 = optimize(best, control);
    record(StageStats(step7));
    if (options.compare_routes_above <= 0 ||
        !(step7.energy_after > options.compare_routes_above * symmetric_dirichlet(mesh_rest, F, P_fitted)))
      return;
    if (control.expired()) {  // a comparison was due, but no time is left for it
      comparison_skipped = true;
      return;
    }
    // The first pull of every route and step rule still to come, the winner's own pair aside
    // (its later strengths, and those of the others, lowered no energy more on the benchmark).
    const Attempt& winner = attempts[won];
    std::vector<std::pair<const Goals*, SdMethod>> tried;
    if (winner.route) tried.emplace_back(winner.route, winner.method);
    std::vector<int> others;
    for (std::size_t j = won + 1; j < attempts.size(); ++j) {
      const std::pair<const Goals*, SdMethod> pair{attempts[j].route, attempts[j].method};
      if (std::find(tried.begin(), tried.end(), pair) != tried.end()) continue;
      tried.push_back(pair);
      others.push_back(static_cast<int>(j));
    }
    if (others.empty()) return;
    const int numbered = ++attempt;  // Progress numbers them on, whatever their place in `attempts`
    int taken = 0, outcomes = 0;
    double step_seconds = control.step_seconds;
    run_in_order(
        static_cast<int>(others.size()),
        [&](int k, const StageControl& c) {
          Outcome out = run_one(others[k], c);
          if (out.flips == 0) {
            out.stages.push_back(optimize(out.P, c));
            out.step_seconds = c.step_seconds;
          }
          return out;
        },
        [&](int k, Outcome& out) {
          if (out.flips == 0 && out.stages.back().energy_after < step7.energy_after)
            step7 = out.stages.back(), best = std::move(out.P);
          comparison_cut_short = comparison_cut_short || any_stopped_by_time(out.stages);
          step_seconds = absorb(out);
          taken = k, ++outcomes;
          return true;
        });
    comparison_cut_short = comparison_cut_short || outcomes < static_cast<int>(others.size());
    attempt = numbered + taken;  // the last one made (one the deadline kept from starting is not)
    control.step_seconds = step_seconds;
  }

  // Runs attempts 0..count-1 of constrain(), `threads` at a time in their order (as
  // run_one(i, control)), and hands their outcomes to take(i, outcome) one by one in that order, on
  // this thread, until take returns false; the attempts after that one are cancelled and dropped.
  // take therefore sees what a run of one attempt after the other would have seen, whatever the
  // thread count: each attempt starts from the same fitted P0 and shares nothing with the others.
  // So does the progress callback: an attempt's reports reach it while the attempt is the first
  // not yet taken, and those it made before wait until then.
  template <class RunOne, class Take>
  void run_in_order(int count, RunOne run_one, Take take) {
    struct Slot {
      std::optional<Outcome> outcome;
      std::exception_ptr error;
      std::atomic<bool> cancelled{false};
      std::vector<std::pair<std::string, double>> reports;  // its progress while not at the head
    };
    std::vector<Slot> slots(count);
    std::mutex mutex;  // guards the slots (but `cancelled`), next, stop, head, attempt and progress
    std::condition_variable changed;
    int next = 0, head = 0;
    bool stop = false;
    const int first = attempt;
    auto control_for = [&](int i) {
      StageControl c = control;
      c.cancelled = &slots[i].cancelled;
      if (c.progress)
        c.progress = [&, i](const std::string& stage, double fraction) {
          const std::lock_guard<std::mutex> lock(mutex);
          if (i == head) control.report(stage, fraction);
          else slots[i].reports.emplace_back(stage, fraction);
        };
      return c;
    };
    auto work = [&] {
      for (;;) {
        int i;
        std::optional<StageControl> worker_control;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          // The first attempt always runs (the jump; in a comparison, whose caller checked the
          // deadline, the first compared pull); the others only before the deadline.
          if (stop || next == count || (next > 0 && control.expired())) {
            stop = true;
            changed.notify_all();
            return;
          }
          i = next++;
          try {
            worker_control = control_for(i);
          } catch (...) {
            slots[i].error = std::current_exception();
            changed.notify_all();
            continue;
          }
        }
        std::optional<Outcome> outcome;
        std::exception_ptr error;
        try {
          outcome = run_one(i, *worker_control);
        } catch (...) {
          error = std::current_exception();
        }
        const std::lock_guard<std::mutex> lock(mutex);
        slots[i].outcome = std::move(outcome);
        slots[i].error = error;
        changed.notify_all();
      }
    };
    const int threads = std::min(worker_threads(), count);
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(std::max(threads, 1)));
    auto stop_all = [&] {
      {
        const std::lock_guard<std::mutex> lock(mutex);
        stop = true;
        for (Slot& slot : slots) slot.cancelled = true;
      }
      for (std::thread& thread : pool) thread.join();
      pool.clear();
    };
    struct JoinOnExit {
      std::function<void()> run;
      ~JoinOnExit() { run(); }
    } join_on_exit{stop_all};
    for (int k = 0; k < threads && threads > 1; ++k) {
      try {
        pool.emplace_back(work);
      } catch (...) {  // no thread to be had (system_error, bad_alloc): the ones there are do it all
        break;
      }
    }
    for (int i = 0; i < count; ++i) {
      std::unique_lock<std::mutex> lock(mutex);
      // The attempt's progress so far, then as it comes: the reports of one attempt after the other.
      head = i, attempt = first + i;
      for (const auto& [stage, fraction] : slots[i].reports) control.report(stage, fraction);
      slots[i].reports.clear();
      if (pool.empty()) {  // one at a time, here
        if (i > 0 && control.expired()) return;
        lock.unlock();
        Outcome outcome = run_one(i, control_for(i));
        if (!take(i, outcome)) return;
        continue;
      }
      changed.wait(lock, [&] { return slots[i].outcome || slots[i].error || (stop && i >= next); });
      if (slots[i].error) {
        const std::exception_ptr error = slots[i].error;
        lock.unlock();
        stop_all();
        std::rethrow_exception(error);
      }
      if (!slots[i].outcome) return;  // never started: the deadline passed first
      Outcome outcome = std::move(*slots[i].outcome);
      slots[i].outcome.reset();
      lock.unlock();
      if (!take(i, outcome)) return;
    }
  }

  // Options::threads, as it can be honoured.
  int worker_threads() const {
    if (!detail::SparseCholesky::concurrent_use_is_safe()) return 1;
    if (options.threads > 0) return options.threads;
    return std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 4);
  }

  // What made the stages stop early (StageControl::expired()), in the result and as its message
  // begins.
  std::string interrupted() {
    result.interruption = control.is_stop_requested() ? Interruption::stop_request : Interruption::time_limit;
    return result.interruption == Interruption::stop_request ? "stopped on request" : "time limit reached";
  }

  // `start`: when solve() was entered, so that Result::seconds covers the whole call.
  Result run(StageControl::Clock::time_point start) {
    const int n = static_cast<int>(V.rows());
    boundary_loop = analyze_topology(F, n).boundary_loops.front();
    mesh_rest = rest_shape(V, F);

    Eigen::MatrixX2d P0, UV;
    int fewest = std::numeric_limits<int>::max();  // a failure returns the attempt that left the fewest flips
    int flips = 0;
    try {
      // 1. init: an injective layout without constraints.
      control.report("init", 0);
      StageStats init = initial_layout(V, F, P0, options.init, exact_newton(), control);
      result.initial_energy = symmetric_dirichlet(V, F, P0);
      record(std::move(init));
      reserve_time_for_verifying(P0);

      // 2–5'.
      flips = constrain(P0, UV, fewest);

      // 1'. When every attempt fails, all of them again from P0s made by other inits.
      for (const int scaf_iterations : options.restart_inits) {
        if (flips == 0 || control.expired()) break;
        InitOptions other = options.init;
        other.scaf_iterations = scaf_iterations;
        ++attempt;
        control.report("init", 0);
        record(initial_layout(V, F, P0, other, exact_newton(), control));
        flips = constrain(P0, UV, fewest);
      }
    } catch (const InputError& e) {
      // The input passed every check, so a stage refusing the layout it was handed is the solver
      // failing, not the input (a mesh whose features span more than double precision, once
      // placed at the targets, can get two boundary vertices rounded to one point): an answer,
      // with the best layout so far. It ends the solve, the attempts still to come included.
      if (progress_threw) throw;
      const Eigen::MatrixX2d layout = UV.rows() > 0 ? UV : P0.rows() > 0 ? P0 : Eigen::MatrixX2d::Zero(n, 2);
      return finish(layout, std::string("stopped, a stage could not go on: ") + e.what(), start);
    }
    if (flips > 0) {
      // Cut short: a stage stopped early (on the deadline, or on its prediction that its next
      // step would pass it), or attempts were left unstarted (the deadline had passed).
      const bool cut = control.expired() || any_stopped_by_time(result.stages);
      std::string why = cut ? interrupted() : "flips remain after " + std::to_string(result.remesh_rounds) + " remesh round(s)";
      return finish(UV, why, start, fewest);
    }
    // 7. (in optimize_and_compare) lowered the distortion with the constrained vertices fixed,
    // staying injective.
    control.report("sd_optimizer", 1);
    std::string cut_short;
    if (step7.stopped_by_time)
      cut_short = interrupted() + (step7.iterations == 0 ? " before" : " during") + " distortion optimization";
    else if (comparison_cut_short || comparison_skipped)
      cut_short = interrupted() + (comparison_skipped ? " before" : " while") + " comparing other routes' layouts";
    return finish(UV, cut_short, start);
  }
};

// Every option up front, named as the user wrote it: a stage that runs only on some inputs (flip
// removal, remeshing) would otherwise refuse its options on those alone, midway.
void validate_solve_options(const Options& options) {
  require_option(options.time_limit_s >= 0, "Options::time_limit_s", "must be 0 (none) or positive", options.time_limit_s);
  // Each running attempt holds a copy of the problem: a bound keeps a typo from exhausting memory.
  require_option(options.threads >= 0 && options.threads <= 256, "Options::threads",
                 "must be 0 (one per core) to 256", options.threads);
  validate_options(options.init, "Options::init");
  validate_options(options.similarity, "Options::similarity");
  validate_options(options.scaffold, "Options::scaffold");
  validate_options(options.flips, "Options::flips");
  validate_options(options.remesh, "Options::remesh");
  validate_options(options.sd, "Options::sd");
  // Attempts on several threads would add into one SdProfile at once.
  require_option(options.sd.profile == nullptr || options.threads == 1, "Options::threads",
                 "must be 1 when Options::sd.profile is set", options.threads);
  require_option(options.max_remesh_rounds >= 0, "Options::max_remesh_rounds", "must be 0 or more",
                 options.max_remesh_rounds);
  require_option(options.remesh_stall_rounds >= 0, "Options::remesh_stall_rounds", "must be 0 (never) or more",
                 options.remesh_stall_rounds);
  require_option(options.max_pull_iterations >= 1, "Options::max_pull_iterations", "must be 1 or more",
                 options.max_pull_iterations);
  // A list's entries are named by index: "Options::pull_strengths[1] must be ...".
  auto entry = [](const char* list, std::size_t i) { return std::string(list) + "[" + std::to_string(i) + "]"; };
  for (std::size_t i = 0; i < options.pull_strengths.size(); ++i)
    require_option(options.pull_strengths[i] > 0 && std::isfinite(options.pull_strengths[i]),
                   entry("Options::pull_strengths", i), "must be positive and finite", options.pull_strengths[i]);
  // The routes' waypoints are all made before the first leg: a bound keeps them few.
  require_option(options.pull_groups <= 1000, "Options::pull_groups", "must be at most 1000", options.pull_groups);
  require_option(options.pull_path_steps <= 1000, "Options::pull_path_steps", "must be at most 1000",
                 options.pull_path_steps);
  require_option(options.pull_handle_rings >= 0 && options.pull_handle_rings <= 1000, "Options::pull_handle_rings",
                 "must be 0 to 1000", options.pull_handle_rings);
  for (std::size_t i = 0; i < options.pull_methods.size(); ++i)
    require_option(is_sd_method(options.pull_methods[i]), entry("Options::pull_methods", i),
                   "must be ProjectedNewton, Slim or Hybrid", static_cast<int>(options.pull_methods[i]));
  require_option(options.compare_routes_above >= 0 && !std::isnan(options.compare_routes_above),
                 "Options::compare_routes_above", "must be 0 (never) or more", options.compare_routes_above);
  for (std::size_t i = 0; i < options.restart_inits.size(); ++i)
    require_option(options.restart_inits[i] >= -1, entry("Options::restart_inits", i),
                   "must be a SCAF iteration count (-1 = to convergence)", options.restart_inits[i]);
}

}  // namespace

Result solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const ConstraintMap& constraints,
             const Options& options) {
  // The time limit and Result::seconds count the input checks too (validate_for_solve is a
  // pass over the whole mesh).
  const auto entered = StageControl::Clock::now();
  validate_solve_options(options);  // first: it is cheap
  std::vector<std::string> warnings = validate_disk_mesh(V, F);
  validate_constraints(F, static_cast<int>(V.rows()), constraints);
  validate_for_solve(V, F, constraints);
  Pipeline pipeline{V, F, constraints, options, {}, {}, {}, {}, 1, {}};
  // A limit past the clock's range (about 292 years of nanoseconds from its epoch) is none: the
  // sum would overflow into the past and stop the run at once.
  const double seconds_left_on_clock = std::chrono::duration<double>(StageControl::Clock::time_point::max() - entered).count();
  if (options.time_limit_s > 0 && options.time_limit_s < 0.5 * seconds_left_on_clock)
    pipeline.control.deadline = entered + std::chrono::duration_cast<StageControl::Clock::duration>(
                                          std::chrono::duration<double>(options.time_limit_s));
  pipeline.control.stop_requested = options.stop_requested;
  if (options.progress)
    pipeline.control.progress = [&options, &pipeline, attempts = pipeline.most_attempts()](const std::string& stage,
                                                                                          double fraction) {
      try {
        options.progress(Progress{stage, fraction, pipeline.attempt, attempts});
      } catch (...) {
        pipeline.progress_threw = true;
        throw;
      }
    };
  Result result = pipeline.run(entered);
  result.warnings = std::move(warnings);
  return result;
}

Result solve(Mesh& mesh, const ConstraintMap& constraints, const Options& options) {
  Result result = solve(vertices(mesh), faces(mesh), constraints, options);
  set_texcoords(mesh, result.uv);
  return result;
}

Result solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::VectorXi& b,
             const Eigen::MatrixX2d& bc, const Options& options) {
  if (b.size() != bc.rows())
    throw InputError("b has " + std::to_string(b.size()) + " entries but bc has " + std::to_string(bc.rows()) +
                     " rows (one target per entry of b)");
  ConstraintMap constraints;
  for (Eigen::Index j = 0; j < b.size(); ++j) {
    const Eigen::Vector2d target = bc.row(j).transpose();
    if (!target.allFinite())  // before the comparison below, which NaN would fail
      throw InputError("row " + std::to_string(j) + " of bc (the target of vertex " + std::to_string(b(j)) +
                       ") is not finite");
    const auto [it, inserted] = constraints.emplace(b(j), target);
    if (!inserted && it->second != target) {
      Eigen::Index first = 0;
      while (b(first) != b(j)) ++first;
      throw InputError("vertex " + std::to_string(b(j)) + " is constrained twice, to different targets: rows " +
                       std::to_string(first) + " and " + std::to_string(j) + " of b and bc");
    }
  }
  return solve(V, F, constraints, options);
}

}  // namespace injective_param
