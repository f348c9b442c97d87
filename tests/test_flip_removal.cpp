#include <injective_param/flip_removal.hpp>
#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace injective_param;

namespace {

// ---- test meshes ------------------------------------------------------------------------------

struct Layout {
  Eigen::MatrixX2d X;
  Eigen::MatrixXi F;
  std::vector<int> fixed;
};

Eigen::MatrixXd lift(const Eigen::MatrixX2d& X) {
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(X.rows(), 3);
  V.leftCols(2) = X;
  return V;
}

// N×N vertices on the unit-spaced grid (vertex j·N + i at (i, j)), cells split by alternating
// diagonals, all triangles CCW; the boundary is fixed.
Layout grid(int N) {
  Layout g;
  g.X.resize(N * N, 2);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) g.X.row(j * N + i) << i, j;
  g.F.resize(2 * (N - 1) * (N - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < N; ++j)
    for (int i = 0; i + 1 < N; ++i) {
      const int a = j * N + i, b = a + 1, c = a + N + 1, d = a + N;
      if ((i + j) % 2 == 0) {
        g.F.row(f++) << a, b, c;
        g.F.row(f++) << a, c, d;
      } else {
        g.F.row(f++) << a, b, d;
        g.F.row(f++) << b, c, d;
      }
    }
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i)
      if (i == 0 || j == 0 || i == N - 1 || j == N - 1) g.fixed.push_back(j * N + i);
  return g;
}

// Concentric rings around a centre vertex: ring k has counts[k] vertices at radius radii[k],
// its vertex 0 at angle 0; consecutive rings are zipped by angle into CCW triangles.
struct Rings {
  Layout layout;
  std::vector<std::vector<int>> rings;  // rings[0] = {centre}
  int num_faces_inside(size_t ring) const {  // faces are made centre outwards: these come first
    size_t count = rings[1].size();
    for (size_t k = 1; k < ring; ++k) count += rings[k].size() + rings[k + 1].size();
    return static_cast<int>(count);
  }
};

Rings rings(const std::vector<int>& counts, const std::vector<double>& radii) {
  Rings r;
  std::vector<Eigen::RowVector2d> points{Eigen::RowVector2d(0, 0)};
  r.rings.push_back({0});
  for (size_t k = 1; k < counts.size(); ++k) {
    r.rings.emplace_back();
    for (int i = 0; i < counts[k]; ++i) {
      const double angle = 2 * M_PI * i / counts[k];
      r.rings.back().push_back(static_cast<int>(points.size()));
      points.emplace_back(radii[k] * std::cos(angle), radii[k] * std::sin(angle));
    }
  }
  std::vector<Eigen::RowVector3i> faces;
  for (int i = 0; i < counts[1]; ++i) faces.emplace_back(0, r.rings[1][i], r.rings[1][(i + 1) % counts[1]]);
  for (size_t k = 1; k + 1 < counts.size(); ++k) {
    const std::vector<int>& a = r.rings[k];
    const std::vector<int>& b = r.rings[k + 1];
    const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
    for (int i = 0, j = 0; i < na || j < nb;) {
      // Advance on the ring whose next vertex comes first in angle (ties: the inner one).
      const bool inner = j == nb || (i < na && double(i + 1) / na <= double(j + 1) / nb);
      if (inner) {
        faces.emplace_back(a[i], b[j % nb], a[(i + 1) % na]);
        ++i;
      } else {
        faces.emplace_back(a[i % na], b[j], b[(j + 1) % nb]);
        ++j;
      }
    }
  }
  r.layout.X.resize(points.size(), 2);
  for (size_t v = 0; v < points.size(); ++v) r.layout.X.row(v) = points[v];
  r.layout.F.resize(faces.size(), 3);
  for (size_t f = 0; f < faces.size(); ++f) r.layout.F.row(f) = faces[f];
  return r;
}

// A disk P (centre + rings of 6, 12, 18, 24 vertices, radius 1) inside a hand-made scaffold S
// (4 rings of 24 vertices out to radius 3, outer ring fixed), as one union triangulation.
Rings disk_with_scaffold() {
  Rings r = rings({1, 6, 12, 18, 24, 24, 24, 24, 24}, {0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0});
  r.layout.fixed = r.rings.back();
  return r;
}

// ---- checks -----------------------------------------------------------------------------------

int nonpositive(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X) {
  const Certificate c = verify(F, X);
  return c.flipped + c.degenerate;
}

bool same_bits(const Eigen::MatrixX2d& A, const Eigen::MatrixX2d& B) {
  return A.rows() == B.rows() && (A.array() == B.array()).all();
}

void check_fixed_unchanged(const Layout& before, const Eigen::MatrixX2d& X) {
  for (int v : before.fixed) {
    INFO("fixed vertex " << v);
    CHECK(X(v, 0) == before.X(v, 0));
    CHECK(X(v, 1) == before.X(v, 1));
  }
}

// The count the stage reports is the best of its history, and the history has one entry per
// iteration.
void check_history(const StageStats& s) {
  CHECK(s.stage == "flip_removal");
  CHECK(static_cast<int>(s.history.size()) == s.iterations);
  double best = s.flips_before;
  for (double h : s.history) best = std::min(best, h);
  CHECK(s.flips_after == best);
  CHECK(s.flips_after <= s.flips_before);
}

// Singular values (σ1 >= σ2, σ2 signed) of a 2×2 matrix, from its conformal/anticonformal parts.
Eigen::Vector2d signed_singular_values(const Eigen::Matrix2d& J) {
  const double ra = std::hypot(0.5 * (J(0, 0) + J(1, 1)), 0.5 * (J(1, 0) - J(0, 1)));
  const double rb = std::hypot(0.5 * (J(0, 0) - J(1, 1)), 0.5 * (J(1, 0) + J(0, 1)));
  return {ra + rb, ra - rb};
}

Eigen::Matrix2d rotation(double angle) {
  Eigen::Matrix2d R;
  R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return R;
}

}  // namespace

// ---- local step -------------------------------------------------------------------------------

TEST_CASE("project_jacobian lands in the bounded-distortion set and is the nearest point of it",
          "[flip_removal]") {
  std::mt19937 rng(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  struct Bounds { double lo, hi, K; };
  const double inf = std::numeric_limits<double>::infinity();
  for (const Bounds b : {Bounds{0.1, inf, 5}, Bounds{0.3, 2.0, 3}, Bounds{0.5, 0.8, 4}, Bounds{0.2, inf, 1},
                         Bounds{0.05, inf, inf}, Bounds{0.4, 1.5, inf}}) {
    INFO("lo " << b.lo << " hi " << b.hi << " K " << b.K);
    for (int trial = 0; trial < 300; ++trial) {
      Eigen::Matrix2d J;
      J << normal(rng), normal(rng), normal(rng), normal(rng);
      if (trial == 0) J << 1, 0, 0, -1;  // a pure reflection: its plain projection is det = 0
      if (trial == 1) J.setZero();
      const Eigen::Matrix2d P = project_jacobian(J, b.lo, b.hi, b.K);
      const Eigen::Vector2d s = signed_singular_values(P);
      const double tol = 1e-12;
      CHECK(P.determinant() > 0);
      CHECK(s(1) >= b.lo * (1 - tol));
      CHECK(s(0) <= b.hi * (1 + tol));
      CHECK(s(0) <= b.K * s(1) * (1 + tol));
      // Already admissible: returned unchanged, to the bit.
      const Eigen::Matrix2d PP = project_jacobian(P, b.lo, b.hi, b.K);
      CHECK((PP - P).norm() <= 1e-12 * (1 + P.norm()));
      // No admissible matrix R(φ) diag(σ1, σ2) R(θ) is closer to J.
      const double distance = (J - P).norm();
      for (int k = 0; k < 50; ++k) {
        const double s2 = b.lo + unit(rng) * (std::min(b.hi, 3.0) - b.lo);
        const double s1_max = std::min({b.hi, b.K * s2, 4.0});
        const double s1 = s2 + unit(rng) * (s1_max - s2);
        const Eigen::Matrix2d M = rotation(2 * M_PI * unit(rng)) * Eigen::Vector2d(s1, s2).asDiagonal() *
                                  rotation(2 * M_PI * unit(rng));
        CHECK(distance <= (J - M).norm() + 1e-12);
      }
    }
  }
}

TEST_CASE("remove_flips untangles a grid around interior vertices moved by several cells", "[flip_removal]") {
  for (const double shift : {2.0, 3.0}) {
    INFO("shift " << shift << " cells");
    Layout g = grid(20);
    const int N = 20;
    const int moved[3] = {5 * N + 5, 6 * N + 14, 14 * N + 9};
    const Eigen::RowVector2d offsets[3] = {{shift, 0}, {0, shift}, {-shift, -shift}};
    for (int k = 0; k < 3; ++k) {
      g.X.row(moved[k]) += offsets[k];
      g.fixed.push_back(moved[k]);
    }
    // One vertex referenced by no face: it must stay where it is.
    g.X.conservativeResize(g.X.rows() + 1, 2);
    g.X.row(g.X.rows() - 1) << 1e3, -1e3;
    const Layout before = g;
    const RestShape rest = rest_shape(lift(grid(N).X), g.F);  // the undeformed grid

    const StageStats s = remove_flips(g.F, rest, g.X, g.fixed);
    CHECK(s.flips_before > 0);
    CHECK(s.flips_before == nonpositive(g.F, before.X));
    CHECK(s.flips_after == 0);
    const Certificate c = verify(g.F, g.X);
    CHECK(c.flipped == 0);
    CHECK(c.degenerate == 0);
    CHECK(c.injective);  // boundary fixed and all triangles positive
    check_fixed_unchanged(before, g.X);
    CHECK(g.X.row(g.X.rows() - 1) == before.X.row(g.X.rows() - 1));
    check_history(s);
    CHECK(s.history.back() == 0);
    CHECK_FALSE(s.stopped_by_time);
  }
}

TEST_CASE("remove_flips on a disk and its scaffold moves the scaffold out of the way", "[flip_removal]") {
  // Two vertices of P are dragged across the layout (by 1.7 of P's radius 1, towards a box at
  // radius 3): P must follow and the scaffold on that side must compress without flipping.
  for (const Eigen::RowVector2d& direction : {Eigen::RowVector2d(1, 0), Eigen::RowVector2d(0.6, 0.8)}) {
    INFO("direction " << direction);
    Rings r = disk_with_scaffold();
    Layout& u = r.layout;
    const RestShape rest = rest_shape(lift(u.X), u.F);  // P: its flat shape; S: as built
    const int a = r.rings[2][0], b = r.rings[2][6];     // at (0.5, 0) and (-0.5, 0)
    for (int v : {a, b}) {
      u.X.row(v) += 1.7 * direction;
      u.fixed.push_back(v);
    }
    const Layout before = u;
    const StageStats s = remove_flips(u.F, rest, u.X, u.fixed);
    CHECK(s.flips_before > 0);
    CHECK(s.flips_after == 0);
    const Certificate c = verify(u.F, u.X);
    CHECK(c.flipped == 0);
    CHECK(c.degenerate == 0);
    CHECK(c.injective);
    // P alone is then a disk with a simple boundary: injective on its own.
    const int num_p_faces = r.num_faces_inside(4);
    CHECK(verify(u.F.topRows(num_p_faces), u.X).injective);
    check_fixed_unchanged(before, u.X);
    check_history(s);
  }
}

TEST_CASE("remove_flips on a disk and its scaffold finds the half twist of a swap", "[flip_removal]") {
  // Two constrained vertices of P exchange places: P has to turn by half a revolution around
  // them and the scaffold has to absorb the twist. (The same swap between the opposite vertices
  // of ring 2 stalls in a symmetric fold: see flip_removal.hpp on the method's limits.)
  struct Swap { size_t ring; int first, second; };
  for (const Swap swap : {Swap{4, 0, 12}, Swap{3, 0, 9}}) {  // diametrically opposite
    INFO("ring " << swap.ring << ", vertices " << swap.first << " and " << swap.second);
    Rings r = disk_with_scaffold();
    Layout& u = r.layout;
    const RestShape rest = rest_shape(lift(u.X), u.F);
    const int a = r.rings[swap.ring][swap.first], b = r.rings[swap.ring][swap.second];
    u.X.row(a).swap(u.X.row(b));
    u.fixed.push_back(a);
    u.fixed.push_back(b);
    const Layout before = u;
    const StageStats s = remove_flips(u.F, rest, u.X, u.fixed);
    CHECK(s.flips_before > 0);
    CHECK(s.flips_after == 0);
    CHECK(verify(u.F, u.X).injective);
    CHECK(verify(u.F.topRows(r.num_faces_inside(4)), u.X).injective);
    check_fixed_unchanged(before, u.X);
    check_history(s);
  }
}

TEST_CASE("remove_flips terminates on layouts that no position can fix", "[flip_removal]") {
  SECTION("a triangle whose three corners are fixed clockwise") {
    Layout g = grid(8);
    const int N = 8;
    // Mirror the three corners of one interior triangle about its centroid's vertical line.
    const Eigen::RowVector3i face = g.F.row(2 * (3 * (N - 1) + 3));
    const double cx = (g.X(face(0), 0) + g.X(face(1), 0) + g.X(face(2), 0)) / 3;
    for (int c = 0; c < 3; ++c) {
      g.X(face(c), 0) = 2 * cx - g.X(face(c), 0);
      g.fixed.push_back(face(c));
    }
    const Layout before = g;
    FlipRemovalOptions options;
    options.stall_iterations = 30;
    const StageStats s = remove_flips(g.F, rest_shape(lift(grid(N).X), g.F), g.X, g.fixed, options);
    CHECK(s.flips_after >= 1);
    CHECK(s.flips_after == nonpositive(g.F, g.X));
    CHECK(s.iterations <= options.max_iterations);
    CHECK(s.iterations >= options.stall_iterations);  // ended by the stall rule
    CHECK_FALSE(s.stopped_by_time);
    check_fixed_unchanged(before, g.X);
    check_history(s);
  }
  SECTION("a free vertex inside a fixed ring that runs clockwise") {
    // Any position of the centre gives the six triangles a total signed area of minus the
    // hexagon's: at least one is negative.
    Rings r = rings({1, 6}, {0, 1});
    Layout& u = r.layout;
    for (int v : r.rings[1]) {
      u.X(v, 1) = -u.X(v, 1);
      u.fixed.push_back(v);
    }
    const RestShape rest = rest_shape(lift(rings({1, 6}, {0, 1}).layout.X), u.F);
    FlipRemovalOptions options;
    options.max_iterations = 40;
    options.stall_iterations = 1000000;  // only max_iterations can end it
    const StageStats s = remove_flips(u.F, rest, u.X, u.fixed, options);
    CHECK(s.flips_after >= 1);
    CHECK(s.iterations == options.max_iterations);
    check_history(s);
    CHECK(u.X.allFinite());
  }
  SECTION("a single fixed clockwise triangle: nothing can move") {
    Eigen::MatrixX2d X(3, 2);
    X << 0, 0, 0, 1, 1, 0;
    const Eigen::MatrixXi F = (Eigen::MatrixXi(1, 3) << 0, 1, 2).finished();
    const Eigen::MatrixX2d before = X;
    const StageStats s = remove_flips(F, rest_shape(lift(X), F), X, {0, 1, 2});
    CHECK(s.flips_before == 1);
    CHECK(s.flips_after == 1);
    CHECK(s.iterations == FlipRemovalOptions{}.stall_iterations);
    CHECK(same_bits(X, before));
  }
}

TEST_CASE("remove_flips holds a component without fixed vertices by its lowest vertex", "[flip_removal]") {
  // Component A: a grid with a moved fixed vertex. Component B: a free fan with its centre
  // pushed outside (flipped faces) and no fixed vertex at all.
  Layout g = grid(8);
  g.X.row(3 * 8 + 3) += Eigen::RowVector2d(1.5, 0.5);
  g.fixed.push_back(3 * 8 + 3);
  Rings fan = rings({1, 6}, {0, 1});
  const int offset = static_cast<int>(g.X.rows());
  Eigen::MatrixX2d X(offset + fan.layout.X.rows(), 2);
  X << g.X, fan.layout.X.rowwise() + Eigen::RowVector2d(20, 0);
  Eigen::MatrixXi F(g.F.rows() + fan.layout.F.rows(), 3);
  F << g.F, fan.layout.F.array() + offset;
  Eigen::MatrixX2d rest_X = X;
  rest_X.topRows(offset) = grid(8).X;
  const RestShape rest = rest_shape(lift(rest_X), F);
  X.row(offset) += Eigen::RowVector2d(1.6, 0.3);  // the fan's centre, now outside its ring
  const Eigen::MatrixX2d before = X;

  const StageStats s = remove_flips(F, rest, X, g.fixed);
  CHECK(s.flips_before > 0);
  CHECK(s.flips_after == 0);
  CHECK(nonpositive(F, X) == 0);
  CHECK(X.row(offset) == before.row(offset));  // B's lowest vertex anchors it
  for (int v : g.fixed) CHECK(X.row(v) == before.row(v));
}

TEST_CASE("remove_flips is deterministic", "[flip_removal]") {
  auto run = []() {
    Rings r = disk_with_scaffold();
    const RestShape rest = rest_shape(lift(r.layout.X), r.layout.F);
    for (int v : {r.rings[2][0], r.rings[3][9]}) {
      r.layout.X.row(v) += Eigen::RowVector2d(1.2, -0.4);
      r.layout.fixed.push_back(v);
    }
    const StageStats s = remove_flips(r.layout.F, rest, r.layout.X, r.layout.fixed);
    return std::make_pair(r.layout.X, s.history);
  };
  const auto first = run();
  const auto second = run();
  CHECK(same_bits(first.first, second.first));
  CHECK(first.second == second.second);
}

TEST_CASE("remove_flips honours the deadline and reports progress", "[flip_removal]") {
  Layout g = grid(20);
  g.X.row(5 * 20 + 5) += Eigen::RowVector2d(3, 0);
  g.fixed.push_back(5 * 20 + 5);
  const RestShape rest = rest_shape(lift(grid(20).X), g.F);

  SECTION("an expired deadline returns at once with the input") {
    StageControl control;
    control.deadline = StageControl::Clock::now() - std::chrono::seconds(1);
    const Eigen::MatrixX2d before = g.X;
    const StageStats s = remove_flips(g.F, rest, g.X, g.fixed, {}, control);
    CHECK(s.stopped_by_time);
    CHECK(s.iterations == 0);
    CHECK(s.history.empty());
    CHECK(s.flips_before > 0);
    CHECK(s.flips_after == s.flips_before);
    CHECK(s.seconds < 1.0);
    CHECK(same_bits(g.X, before));
  }
  SECTION("no factorization starts that a SCAF iteration's duration says would end past the deadline") {
    StageControl control;
    control.deadline = StageControl::Clock::now() + std::chrono::seconds(60);
    control.step_seconds = 120;
    const Eigen::MatrixX2d before = g.X;
    const StageStats s = remove_flips(g.F, rest, g.X, g.fixed, {}, control);
    CHECK(s.stopped_by_time);
    CHECK(s.iterations == 0);
    CHECK(s.flips_after == s.flips_before);
    CHECK(same_bits(g.X, before));
    control.step_seconds = 1;  // the same deadline, a short step: it runs
    const StageStats t = remove_flips(g.F, rest, g.X, g.fixed, {}, control);
    CHECK_FALSE(t.stopped_by_time);
    CHECK(t.flips_after == 0);
  }
  SECTION("progress goes from 0 to 1 under the stage's name") {
    std::vector<double> fractions;
    StageControl control;
    control.progress = [&](const std::string& stage, double fraction) {
      CHECK(stage == "flip_removal");
      fractions.push_back(fraction);
    };
    const StageStats s = remove_flips(g.F, rest, g.X, g.fixed, {}, control);
    CHECK(s.flips_after == 0);
    REQUIRE_FALSE(fractions.empty());
    CHECK(fractions.back() == 1.0);
    CHECK(std::is_sorted(fractions.begin(), fractions.end()));
    CHECK(fractions.front() >= 0.0);
  }
}

TEST_CASE("remove_flips leaves a flip-free layout untouched", "[flip_removal]") {
  Layout g = grid(10);
  g.X.row(44) += Eigen::RowVector2d(0.3, 0.2);  // moved, but no triangle flips
  const Eigen::MatrixX2d before = g.X;
  const StageStats s = remove_flips(g.F, rest_shape(lift(grid(10).X), g.F), g.X, g.fixed);
  CHECK(s.flips_before == 0);
  CHECK(s.flips_after == 0);
  CHECK(s.iterations == 0);
  CHECK(same_bits(g.X, before));
}

TEST_CASE("remove_flips rejects malformed input", "[flip_removal]") {
  Layout g = grid(4);
  const RestShape rest = rest_shape(lift(g.X), g.F);
  Eigen::MatrixX2d X = g.X;
  CHECK_THROWS_AS(remove_flips(g.F, rest, X, {99}), InputError);
  Eigen::MatrixXi bad = g.F;
  bad(0, 1) = 16;
  CHECK_THROWS_AS(remove_flips(bad, rest, X, g.fixed), InputError);
  bad(0, 1) = bad(0, 0);
  CHECK_THROWS_AS(remove_flips(bad, rest, X, g.fixed), InputError);
  CHECK_THROWS_AS(remove_flips(g.F.topRows(3), rest, X, g.fixed), InputError);
  X(5, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(remove_flips(g.F, rest, X, g.fixed), InputError);
  X = 1e160 * g.X;  // finite, but its least squares overflowed into a non-finite "best" layout
  CHECK_THROWS_WITH(remove_flips(g.F, rest, X, g.fixed), Catch::Contains("beyond the supported range"));
  RestShape short_rest = rest;
  short_rest.inverse_edges.pop_back();
  X = g.X;
  CHECK_THROWS_WITH(remove_flips(g.F, short_rest, X, g.fixed),
                    Catch::Contains("rest shape has " + std::to_string(g.F.rows()) + " areas and " +
                                    std::to_string(g.F.rows() - 1) + " inverse edge matrices"));
  X = g.X;
  FlipRemovalOptions options;
  options.distortion_bound = 0.5;
  CHECK_THROWS_AS(remove_flips(g.F, rest, X, g.fixed, options), InputError);
}

// Not part of the suite: `test_flip_removal "[.perf]"` measures a ~20k-vertex grid.
TEST_CASE("flip removal on a 141×141 grid", "[.perf][flip_removal]") {
  namespace detail = flip_removal_detail;
  Layout g = grid(141);
  const RestShape rest = rest_shape(lift(g.X), g.F);
  const int moved[5][2] = {{30, 30}, {100, 40}, {70, 70}, {40, 110}, {110, 105}};
  const double offsets[5][2] = {{3, 0}, {0, 3}, {-3, 2}, {2.5, -2.5}, {-1, -3}};
  for (int k = 0; k < 5; ++k) {
    const int v = moved[k][1] * 141 + moved[k][0];
    g.X.row(v) += Eigen::RowVector2d(offsets[k][0], offsets[k][1]);
    g.fixed.push_back(v);
  }
  auto t = StageControl::Clock::now();
  const detail::LeastSquaresFit fit(g.F, rest, g.X, g.fixed);
  const double factor = seconds_since(t);
  t = StageControl::Clock::now();
  const int count = count_nonpositive_triangles(g.F, g.X);
  const double exact_count = seconds_since(t);
  t = StageControl::Clock::now();
  const Certificate certificate = verify(g.F, g.X);
  const double one_verify = seconds_since(t);
  CHECK(count == certificate.flipped + certificate.degenerate);
  std::vector<Eigen::Matrix2d> targets(g.F.rows(), Eigen::Matrix2d::Identity());
  Eigen::MatrixX2d Y = g.X;
  t = StageControl::Clock::now();
  for (int k = 0; k < 10; ++k) fit.solve(targets, Y);
  const double solve = seconds_since(t) / 10;
  t = StageControl::Clock::now();
  const std::vector<double> unit_scale(g.F.rows(), 1.0);
  for (int k = 0; k < 10; ++k) detail::project_jacobians(g.F, g.X, fit, unit_scale, {}, targets);
  const double project = seconds_since(t) / 10;

  const StageStats s = remove_flips(g.F, rest, g.X, g.fixed);
  CHECK(s.flips_after == 0);
  std::printf("141x141 grid (%d vertices, %d faces), 5 vertices moved by ~3 cells: %d -> %d flips in %d "
              "iterations, %.3f s\n  factor %.3f s; per iteration: project %.4f s, solve %.4f s, "
              "exact count %.4f s; one verify() %.4f s\n",
              static_cast<int>(g.X.rows()), static_cast<int>(g.F.rows()), s.flips_before, s.flips_after,
              s.iterations, s.seconds, factor, project, solve, exact_count, one_verify);
}

TEST_CASE("untangle_locally moves a free vertex back into its fan's kernel, never adding flips", "[flip_removal]") {
  // A hexagonal fan whose centre (free) was dragged outside the ring (fixed).
  Eigen::MatrixX2d X(7, 2);
  X.row(0) << 1.7, 0.2;
  for (int k = 0; k < 6; ++k) X.row(k + 1) << std::cos(k * M_PI / 3), std::sin(k * M_PI / 3);
  Eigen::MatrixXi F(6, 3);
  for (int k = 0; k < 6; ++k) F.row(k) << 0, k + 1, (k + 1) % 6 + 1;
  std::vector<char> is_fixed = {0, 1, 1, 1, 1, 1, 1};
  const int before = count_nonpositive_triangles(F, X);
  REQUIRE(before > 0);
  flip_removal_detail::untangle_locally(F, X, is_fixed, 5);
  CHECK(count_nonpositive_triangles(F, X) == 0);
  CHECK(X.row(0).norm() < 0.1);  // the kernel's max–min point of a regular hexagon is its centre
  for (int k = 1; k < 7; ++k) CHECK(X.row(k).norm() == Approx(1.0));

  // Nothing to gain: a fixed centre stays where it is, and the count does not change.
  Eigen::MatrixX2d Y = X;
  Y.row(0) << 1.7, 0.2;
  std::vector<char> all_fixed(7, 1);
  flip_removal_detail::untangle_locally(F, Y, all_fixed, 5);
  CHECK(count_nonpositive_triangles(F, Y) == before);
}

TEST_CASE("untangle_winslow unfolds a grid interior mirrored inside its fixed boundary", "[flip_removal]") {
  // The interior of a 10×10 grid mirrored left to right inside its fixed boundary: every interior
  // triangle is reflected, and the boundary ring is folded against them.
  const int N = 10;
  Layout g = grid(N);
  const Layout reference = grid(N);
  std::vector<char> is_fixed(N * N, 0);
  for (int v : g.fixed) is_fixed[v] = 1;
  for (int v = 0; v < N * N; ++v)
    if (!is_fixed[v]) g.X(v, 0) = (N - 1) - g.X(v, 0);
  const Layout before = g;
  const RestShape rest = rest_shape(lift(reference.X), g.F);
  const int folded = count_nonpositive_triangles(g.F, g.X);
  REQUIRE(folded > 2 * (N - 3) * (N - 3));

  const flip_removal_detail::LeastSquaresFit fit(g.F, rest, g.X, g.fixed);
  REQUIRE(fit.ok());
  const std::vector<double> scale = flip_removal_detail::reference_scales(g.F, rest, g.X, fit);
  const int left = flip_removal_detail::untangle_winslow(g.F, fit, rest, scale, g.X, 10, {});
  CHECK(left == count_nonpositive_triangles(g.F, g.X));
  CHECK(left == 0);
  const Certificate c = verify(g.F, g.X);
  CHECK(c.flipped == 0);
  CHECK(c.degenerate == 0);
  check_fixed_unchanged(before, g.X);

  // With no round to run, or nothing free, nothing moves and the count stays.
  Layout h = before;
  CHECK(flip_removal_detail::untangle_winslow(h.F, fit, rest, scale, h.X, 0, {}) == folded);
  CHECK(h.X == before.X);
  std::vector<int> all(N * N);
  std::iota(all.begin(), all.end(), 0);
  const flip_removal_detail::LeastSquaresFit frozen(h.F, rest, h.X, all);
  CHECK(flip_removal_detail::untangle_winslow(h.F, frozen, rest, scale, h.X, 10, {}) == folded);
  CHECK(h.X == before.X);
}
