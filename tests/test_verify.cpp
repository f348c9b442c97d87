#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>

#include <random>

#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>

using namespace injective_param;
using Catch::Contains;

namespace {

Eigen::MatrixX2d points(std::initializer_list<std::array<double, 2>> rows) {
  Eigen::MatrixX2d P(static_cast<Eigen::Index>(rows.size()), 2);
  Eigen::Index i = 0;
  for (const auto& r : rows) P.row(i++) << r[0], r[1];
  return P;
}

Eigen::MatrixXi triangles(std::initializer_list<std::array<int, 3>> rows) {
  Eigen::MatrixXi F(static_cast<Eigen::Index>(rows.size()), 3);
  Eigen::Index i = 0;
  for (const auto& r : rows) F.row(i++) << r[0], r[1], r[2];
  return F;
}

// nx × ny vertices at integer positions (i, j), vertex j * nx + i, two CCW triangles per cell.
void grid(int nx, int ny, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) V.row(j * nx + i) << i, j, 0;
  F.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx + 1, d = a + nx;
      F.row(f++) << a, b, c;
      F.row(f++) << a, c, d;
    }
}

// The 3×3 grid: faces 0..7 = (0,1,4) (0,4,3) (1,2,5) (1,5,4) (3,4,7) (3,7,6) (4,5,8) (4,8,7);
// vertex 4 = (1, 1) is the only interior vertex.
struct Grid3 {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;
  Grid3() {
    grid(3, 3, V, F);
    UV = V.leftCols(2);
  }
};

// Same faces, listed in reverse order, each starting at a different corner.
Eigen::MatrixXi shuffled(const Eigen::MatrixXi& F) {
  Eigen::MatrixXi G(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) G(f, c) = F(F.rows() - 1 - f, (c + f) % 3);
  return G;
}

// A strip of K quads between radii 1 and 2 wound over more than one full turn: every triangle
// is CCW, but the second lap lies on top of the first.
void spiral_strip(Eigen::MatrixXi& F, Eigen::MatrixX2d& UV) {
  const int K = 40;
  const double step = 2 * M_PI / 30.5;
  UV.resize(2 * (K + 1), 2);
  for (int k = 0; k <= K; ++k) {
    UV.row(2 * k) << std::cos(k * step), std::sin(k * step);               // inner
    UV.row(2 * k + 1) << 2 * std::cos(k * step), 2 * std::sin(k * step);   // outer
  }
  F.resize(2 * K, 3);
  for (int k = 0; k < K; ++k) {
    const int in0 = 2 * k, out0 = in0 + 1, in1 = in0 + 2, out1 = in0 + 3;
    F.row(2 * k) << in0, out0, out1;
    F.row(2 * k + 1) << in0, out1, in1;
  }
}

// A "C" whose upper arm's tip T (vertex 4) lands exactly on the lower arm's top edge B->A, at
// (1.5, 0.5) on the line y = x / 3. Boundary: A X Y Q T U B.
void hook(double tip_y, Eigen::MatrixXi& F, Eigen::MatrixX2d& UV) {
  UV = points({{0, 0}, {4, -1}, {5, 3}, {1, 3}, {1.5, tip_y}, {3, 2}, {3, 1}});
  F = triangles({{0, 1, 6}, {1, 2, 6}, {6, 2, 5}, {5, 2, 3}, {5, 3, 4}});
}

// Fan around vertex 0 = (0, 0) through vertices 1..5 at quarter turns; vertex 5 is given.
void quarter_fan(double last_x, Eigen::MatrixXi& F, Eigen::MatrixX2d& UV) {
  UV = points({{0, 0}, {2, 0}, {0, 1}, {-1, 0}, {0, -1}, {last_x, 0}});
  F = triangles({{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}});
}

double json_number(const std::string& json, const std::string& key) {
  const std::string pattern = "\"" + key + "\": ";
  const std::size_t at = json.find(pattern);
  REQUIRE(at != std::string::npos);
  return std::stod(json.substr(at + pattern.size()));
}

}  // namespace

TEST_CASE("verify certifies a planar grid", "[verify]") {
  Grid3 g;
  const Certificate c = verify(g.V, g.F, g.UV, {});
  CHECK(c.num_faces == 8);
  CHECK(c.flipped == 0);
  CHECK(c.degenerate == 0);
  CHECK(c.first_bad_face == -1);
  CHECK(c.boundary_edges == 8);
  CHECK(c.boundary_loops == 1);
  CHECK(c.nonmanifold_edges == 0);
  CHECK(c.nonmanifold_vertices == 0);
  CHECK(c.boundary_intersections == 0);
  CHECK(c.simple_boundary);
  CHECK(c.injective);
  CHECK(c.success());
  CHECK(c.has_energy);
  CHECK(c.sd_energy == Approx(4.0).epsilon(1e-12));
  CHECK(c.summary().rfind("injective; 0 flipped, 0 degenerate, 0 boundary intersections", 0) == 0);
}

TEST_CASE("verify: an energy beyond double is +inf, not NaN, and the layout still certified", "[verify]") {
  Grid3 g;
  // Sheared, so that det J = ad - bc of Jacobian entries about 1e300 is inf - inf.
  Eigen::Matrix2d shear;
  shear << 1, 0.5, 0.5, 1;
  const Eigen::MatrixX2d huge = 1e300 * g.UV * shear;
  const Certificate c = verify(g.V, g.F, huge, {});
  CHECK(c.injective);
  CHECK(c.has_energy);
  CHECK(c.sd_energy == std::numeric_limits<double>::infinity());
  CHECK_THAT(c.summary(), Contains("SD energy inf"));
  // A non-finite input is another matter: no energy to speak of.
  Eigen::MatrixX2d UV = g.UV;
  UV(4, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK(std::isnan(verify(g.V, g.F, UV, {}).sd_energy));
  Eigen::MatrixXd V = g.V;
  V(2, 1) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(verify(V, g.F, g.UV, {}), Contains("vertex 2 of V is not finite"));
  CHECK_THROWS_WITH(verify(g.V, g.F, g.UV, {}, VerifyOptions{-1}), Contains("constraint_tolerance must be finite and >= 0"));
}

TEST_CASE("verify counts a triangle flipped by moving a vertex across an edge", "[verify]") {
  Grid3 g;
  g.UV.row(4) << 1.75, 0.5;  // beyond edge (1, 5), the line x - y = 1: only face 3 = (1, 5, 4) flips
  const Certificate c = verify(g.F, g.UV);
  CHECK(c.flipped == 1);
  CHECK(c.degenerate == 0);
  CHECK(c.first_bad_face == 3);
  CHECK(c.simple_boundary);  // the boundary did not move
  CHECK_FALSE(c.injective);
  CHECK_FALSE(c.success());
  CHECK(c.summary().rfind("NOT injective: 1 flipped, 0 degenerate (first: face 3)", 0) == 0);
}

TEST_CASE("verify counts an exactly collinear triangle as degenerate", "[verify]") {
  Grid3 g;
  g.UV.row(4) << 1.5, 0.5;  // on the line x - y = 1 through vertices 1 and 5
  const Certificate c = verify(g.V, g.F, g.UV, {});
  CHECK(c.degenerate == 1);
  CHECK(c.flipped == 0);
  CHECK(c.first_bad_face == 3);
  CHECK_FALSE(c.injective);
  CHECK(std::isinf(c.sd_energy));
  CHECK_THAT(to_json(c), Contains("\"sd_energy\": null"));
}

TEST_CASE("verify finds a strip wound over itself although every triangle is positive", "[verify]") {
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;
  spiral_strip(F, UV);
  const Certificate c = verify(F, UV);
  REQUIRE(c.flipped == 0);
  REQUIRE(c.degenerate == 0);
  CHECK(c.boundary_loops == 1);
  CHECK(c.boundary_intersections > 0);
  CHECK_FALSE(c.simple_boundary);
  CHECK_FALSE(c.injective);
  for (int k = 0; k < 4; ++k) CHECK(c.first_intersection[k] >= 0);

  SECTION("the reported pair does not depend on face order") {
    const Certificate d = verify(shuffled(F), UV);
    CHECK(d.boundary_intersections == c.boundary_intersections);
    for (int k = 0; k < 4; ++k) CHECK(d.first_intersection[k] == c.first_intersection[k]);
    CHECK(to_json(d) == to_json(c));
  }
}

TEST_CASE("verify rejects two boundary vertices at the same position", "[verify]") {
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;
  // A full-turn fan whose first and last rim vertices, 1 and 5, both sit at (1, 0).
  quarter_fan(1.0, F, UV);
  UV.row(1) << 1, 0;
  const Certificate c = verify(F, UV);
  REQUIRE(c.flipped == 0);
  REQUIRE(c.degenerate == 0);
  // Edges 0->1 and 5->0 overlap completely; 1->2 and 4->5, 1->2 and 5->0, 0->1 and 4->5 meet at (1, 0).
  CHECK(c.boundary_intersections == 4);
  CHECK_FALSE(c.simple_boundary);
  CHECK_FALSE(c.injective);
}

TEST_CASE("verify decides a boundary vertex touching a boundary edge exactly", "[verify]") {
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;

  SECTION("on the edge") {
    hook(0.5, F, UV);
    const Certificate c = verify(F, UV);
    REQUIRE(c.flipped == 0);
    REQUIRE(c.degenerate == 0);
    CHECK(c.boundary_intersections == 2);  // Q->T and T->U touch B->A at T
    // Boundary edges in key order: 0-1, 6-0, 1-2, 2-3, 3-4, 4-5, 5-6; smallest pair (6->0, 3->4).
    CHECK(c.first_intersection[0] == 6);
    CHECK(c.first_intersection[1] == 0);
    CHECK(c.first_intersection[2] == 3);
    CHECK(c.first_intersection[3] == 4);
    CHECK_FALSE(c.simple_boundary);
    CHECK_FALSE(c.injective);
    CHECK_THAT(c.summary(), Contains("2 boundary intersections (first: edges 6-0 and 3-4)"));
  }
  SECTION("one ulp above the edge, on the material's side") {
    hook(std::nextafter(0.5, 1.0), F, UV);
    const Certificate c = verify(F, UV);
    CHECK(c.boundary_intersections == 0);
    CHECK(c.simple_boundary);
    CHECK(c.injective);
  }
  SECTION("one ulp below the edge, across it") {
    hook(std::nextafter(0.5, 0.0), F, UV);
    const Certificate c = verify(F, UV);
    CHECK(c.flipped == 0);
    CHECK(c.boundary_intersections == 2);
    CHECK_FALSE(c.injective);
  }
}

TEST_CASE("verify accepts consecutive collinear boundary edges going straight", "[verify]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid(4, 2, V, F);  // bottom and top sides are three collinear edges each
  const Certificate c = verify(F, V.leftCols(2));
  CHECK(c.boundary_edges == 8);
  CHECK(c.boundary_intersections == 0);
  CHECK(c.injective);
}

TEST_CASE("verify rejects consecutive boundary edges folding back on each other", "[verify]") {
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;
  quarter_fan(1.0, F, UV);  // last edge 5->0 runs back along the first edge 0->1, halfway
  const Certificate c = verify(F, UV);
  REQUIRE(c.flipped == 0);
  REQUIRE(c.degenerate == 0);
  // The fold itself (edges sharing vertex 0), and vertex 5 lying on edge 0->1 (seen from 4->5).
  CHECK(c.boundary_intersections == 2);
  CHECK(c.first_intersection[0] == 0);
  CHECK(c.first_intersection[1] == 1);
  CHECK(c.first_intersection[2] == 5);
  CHECK(c.first_intersection[3] == 0);
  CHECK_FALSE(c.injective);
}

TEST_CASE("verify tests axis-aligned boundary edges, whose boxes are flat", "[verify]") {
  // Two rectangles crossing like a plus sign: only horizontal and vertical edges meet.
  const Eigen::MatrixX2d UV =
      points({{0, 0}, {4, 0}, {4, 1}, {0, 1}, {2, -1}, {3, -1}, {3, 2}, {2, 2}});
  const Eigen::MatrixXi F = triangles({{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}});
  const Certificate c = verify(F, UV);
  REQUIRE(c.flipped == 0);
  CHECK(c.boundary_loops == 2);
  CHECK(c.boundary_intersections == 4);
  CHECK_FALSE(c.injective);
}

TEST_CASE("verify measures constraint residuals", "[verify]") {
  Grid3 g;
  SECTION("exact") {
    const ConstraintMap constraints{{0, {0.0, 0.0}}, {8, {2.0, 2.0}}};
    const Certificate c = verify(g.V, g.F, g.UV, constraints);
    CHECK(c.num_constraints == 2);
    CHECK(c.max_constraint_residual == 0.0);
    CHECK(c.max_relative_constraint_residual == 0.0);
    CHECK(c.constraints_satisfied);
    CHECK(c.success());
  }
  SECTION("off by 1e-3") {
    const ConstraintMap constraints{{0, {0.0, 0.0}}, {4, {1.0 + 1e-3, 1.0}}, {8, {2.0, 2.0}}};
    const Certificate c = verify(g.V, g.F, g.UV, constraints);
    CHECK(c.max_constraint_residual == Approx(1e-3).margin(1e-12));
    CHECK(c.worst_constraint == 4);
    CHECK(c.max_relative_constraint_residual == Approx(1e-3 / std::sqrt(8.0)).margin(1e-12));
    CHECK_FALSE(c.constraints_satisfied);
    CHECK(c.injective);
    CHECK_FALSE(c.success());
    CHECK_THAT(c.summary(), Contains("at vertex 4") && Contains("over tolerance"));
    // %.17g round-trips the double.
    CHECK(json_number(to_json(c), "max_constraint_residual") == c.max_constraint_residual);
  }
  SECTION("a target far beyond the layout: the residual is a number, not an overflow") {
    const Certificate c = verify(g.V, g.F, g.UV, {{4, {3e200, 4e200}}});
    CHECK(c.max_constraint_residual == Approx(5e200));
    CHECK_FALSE(c.constraints_satisfied);
  }
  SECTION("within a loose tolerance") {
    VerifyOptions loose;
    loose.constraint_tolerance = 1e-2;
    const Certificate c = verify(g.V, g.F, g.UV, {{4, {1.0 + 1e-3, 1.0}}}, loose);
    CHECK(c.constraints_satisfied);
  }
  SECTION("index out of range") {
    REQUIRE_THROWS_AS(verify(g.V, g.F, g.UV, {{9, {0.0, 0.0}}}), InputError);
    REQUIRE_THROWS_WITH(verify(g.V, g.F, g.UV, {{9, {0.0, 0.0}}}), Contains("vertex 9"));
    REQUIRE_THROWS_WITH(verify(g.V, g.F, g.UV, {{-1, {0.0, 0.0}}}), Contains("vertex -1"));
  }
}

TEST_CASE("verify reports the symmetric Dirichlet energy", "[verify]") {
  Grid3 g;
  SECTION("isometry: flattened plane, rotated and translated") {
    const double a = 0.3;
    Eigen::Matrix2d R;
    R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    const Eigen::MatrixX2d UV = (g.UV * R.transpose()).rowwise() + Eigen::RowVector2d(5, -7);
    CHECK(verify(g.V, g.F, UV, {}).sd_energy == Approx(4.0).epsilon(1e-12));
  }
  SECTION("uniform scale by 2: |J|^2 + |J^-1|^2 = 8 + 0.5") {
    CHECK(verify(g.V, g.F, 2.0 * g.UV, {}).sd_energy == Approx(8.5).epsilon(1e-12));
  }
  SECTION("no energy without V") {
    const Certificate c = verify(g.F, g.UV);
    CHECK_FALSE(c.has_energy);
    CHECK(std::isnan(c.sd_energy));
    CHECK_THAT(to_json(c), Contains("\"sd_energy\": null") && Contains("\"has_energy\": false"));
  }
}

TEST_CASE("verify flags non-manifold and inconsistently oriented edges", "[verify]") {
  SECTION("three faces on one edge") {
    const Eigen::MatrixX2d UV = points({{0, 0}, {1, 0}, {0, 1}, {0.5, -1}, {1, 1}});
    const Eigen::MatrixXi F = triangles({{0, 1, 2}, {1, 0, 3}, {0, 1, 4}});
    const Certificate c = verify(F, UV);
    CHECK(c.nonmanifold_edges == 1);
    CHECK_FALSE(c.injective);
  }
  SECTION("two positive faces on the same side of an edge") {
    // Face 1 lies inside face 0, yet the boundary 0 2 1 3 is a simple polygon: only the
    // orientation of the shared edge 0->1 gives the overlap away.
    const Eigen::MatrixX2d UV = points({{0, 0}, {1, 0}, {0, 1}, {0.3, 0.3}});
    const Eigen::MatrixXi F = triangles({{0, 1, 2}, {0, 1, 3}});
    const Certificate c = verify(F, UV);
    REQUIRE(c.flipped == 0);
    CHECK(c.nonmanifold_edges == 1);
    CHECK_FALSE(c.injective);
  }
}

TEST_CASE("verify does not certify fans touching at a shared vertex", "[verify]") {
  // Two triangles sharing only vertex 0; the small one lies inside the big one, and every pair
  // of boundary edges that meets shares vertex 0.
  const Eigen::MatrixX2d UV = points({{0, 0}, {10, 0}, {0, 10}, {2, 1}, {1, 2}});
  const Eigen::MatrixXi F = triangles({{0, 1, 2}, {0, 3, 4}});
  const Certificate c = verify(F, UV);
  REQUIRE(c.flipped == 0);
  CHECK(c.boundary_intersections == 0);
  CHECK(c.nonmanifold_vertices == 1);
  CHECK_FALSE(c.injective);
  CHECK_THAT(c.summary(), Contains("1 non-manifold boundary vertex"));
}

TEST_CASE("verify handles several boundary loops", "[verify]") {
  // Square annulus [0,3]^2 minus [1,2]^2: outer corners 0..3, inner corners 4..7.
  Eigen::MatrixX2d UV = points({{0, 0}, {3, 0}, {3, 3}, {0, 3}, {1, 1}, {2, 1}, {2, 2}, {1, 2}});
  Eigen::MatrixXi F(8, 3);
  for (int k = 0; k < 4; ++k) {
    const int o0 = k, o1 = (k + 1) % 4, i0 = 4 + k, i1 = 4 + (k + 1) % 4;
    F.row(2 * k) << o0, o1, i1;
    F.row(2 * k + 1) << o0, i1, i0;
  }
  auto with_triangle = [&](std::array<double, 2> a, std::array<double, 2> b, std::array<double, 2> c) {
    Eigen::MatrixX2d UV2(UV.rows() + 3, 2);
    UV2 << UV, a[0], a[1], b[0], b[1], c[0], c[1];
    Eigen::MatrixXi F2(F.rows() + 1, 3);
    F2 << F, 8, 9, 10;
    return verify(F2, UV2);
  };

  SECTION("annulus") {
    const Certificate c = verify(F, UV);
    CHECK(c.boundary_loops == 2);
    CHECK(c.nested_loops == 0);
    CHECK(c.injective);
  }
  SECTION("plus a separate triangle in the hole") {
    const Certificate c = with_triangle({1.25, 1.25}, {1.75, 1.25}, {1.5, 1.75});
    CHECK(c.boundary_loops == 3);
    CHECK(c.nested_loops == 0);
    CHECK(c.injective);
  }
  SECTION("plus a separate triangle lying on the annulus") {
    const Certificate c = with_triangle({0.3, 1.4}, {0.7, 1.4}, {0.5, 1.6});
    REQUIRE(c.flipped == 0);
    REQUIRE(c.simple_boundary);
    CHECK(c.nested_loops == 1);
    CHECK_FALSE(c.injective);
    CHECK_THAT(c.summary(), Contains("1 boundary loop inside other triangles"));
  }
  SECTION("plus a separate triangle whose lowest corner is on an interior edge of the annulus") {
    // (0.5, 0.5) is exactly on the diagonal 0-4: the probe point just left of it must be
    // decided by the symbolic perturbation, not by a zero orientation.
    const Certificate c = with_triangle({0.5, 0.5}, {0.7, 0.6}, {0.6, 0.8});
    REQUIRE(c.simple_boundary);
    CHECK(c.nested_loops == 1);
    CHECK_FALSE(c.injective);
  }
  SECTION("plus a separate triangle outside") {
    const Certificate c = with_triangle({4, 0}, {5, 0}, {4, 1});
    CHECK(c.boundary_loops == 3);
    CHECK(c.injective);
  }
  SECTION("plus a triangle touching a corner from outside, one ulp away") {
    const Certificate c = with_triangle({std::nextafter(3.0, 4.0), 3}, {4, 3}, {4, 4});
    CHECK(c.injective);
    const Certificate touching = with_triangle({3, 3}, {4, 3}, {4, 4});
    CHECK(touching.boundary_intersections == 4);  // both edges at each of the two copies of (3, 3)
    CHECK_FALSE(touching.injective);
  }
}

TEST_CASE("verify treats non-finite UVs as uncertified, not as an error", "[verify]") {
  Grid3 g;
  SECTION("interior vertex") {
    g.UV(4, 0) = std::numeric_limits<double>::quiet_NaN();
    const Certificate c = verify(g.V, g.F, g.UV, {{4, {1.0, 1.0}}});
    CHECK(c.non_finite_vertices == 1);
    CHECK(c.degenerate == 6);  // every face around vertex 4
    CHECK(c.first_bad_face == 0);
    CHECK_FALSE(c.injective);
    CHECK(std::isnan(c.max_constraint_residual));
    CHECK(c.worst_constraint == 4);
    CHECK_FALSE(c.constraints_satisfied);
    CHECK_THAT(to_json(c), Contains("\"max_constraint_residual\": null"));
  }
  SECTION("boundary vertex") {
    g.UV(2, 1) = std::numeric_limits<double>::infinity();
    const Certificate c = verify(g.F, g.UV);
    CHECK(c.non_finite_vertices == 1);
    CHECK_FALSE(c.simple_boundary);
    CHECK_FALSE(c.injective);
  }
}

TEST_CASE("verify rejects malformed input", "[verify]") {
  Grid3 g;
  Eigen::MatrixXi bad = g.F;
  bad(2, 1) = 9;
  REQUIRE_THROWS_AS(verify(bad, g.UV), InputError);
  REQUIRE_THROWS_WITH(verify(bad, g.UV), Contains("face 2") && Contains("vertex 9"));
  bad(2, 1) = -3;
  REQUIRE_THROWS_WITH(verify(g.V, bad, g.UV, {}), Contains("face 2"));
  bad = g.F;
  bad(5, 2) = bad(5, 0);
  REQUIRE_THROWS_WITH(verify(bad, g.UV), Contains("face 5") && Contains("repeats"));
  const Eigen::MatrixXi four_columns = Eigen::MatrixXi::Zero(2, 4);
  REQUIRE_THROWS_AS(verify(four_columns, g.UV), InputError);
  REQUIRE_THROWS_WITH(verify(g.V.topRows(8), g.F, g.UV, {}), Contains("rows"));
  REQUIRE_THROWS_AS(verify(g.V.leftCols(2), g.F, g.UV, {}), InputError);
  REQUIRE_THROWS_WITH(verify(g.V, g.F, g.UV, {{1, {std::nan(""), 0.0}}}), Contains("non-finite"));
}

TEST_CASE("verify of no faces is not a certificate", "[verify]") {
  const Certificate c = verify(Eigen::MatrixXi(0, 3), Eigen::MatrixX2d(0, 2));
  CHECK(c.num_faces == 0);
  CHECK_FALSE(c.injective);
  CHECK_THAT(c.summary(), Contains("no faces"));
}

TEST_CASE("to_json writes every field", "[verify]") {
  Grid3 g;
  const std::string json = to_json(verify(g.V, g.F, g.UV, {{0, {0.0, 0.0}}}));
  CHECK(json.front() == '{');
  CHECK(json.back() == '}');
  for (const char* key :
       {"num_faces", "flipped", "degenerate", "first_bad_face", "non_finite_vertices", "boundary_edges",
        "nonmanifold_edges", "nonmanifold_vertices", "boundary_loops", "boundary_intersections",
        "simple_boundary", "nested_loops", "injective", "num_constraints", "max_constraint_residual",
        "worst_constraint", "max_relative_constraint_residual", "constraints_satisfied", "sd_energy",
        "has_energy", "success"})
    CHECK_THAT(json, Contains("\"" + std::string(key) + "\": "));
  CHECK_THAT(json, Contains("\"first_intersection\": [-1, -1, -1, -1]"));
  CHECK_THAT(json, Contains("\"injective\": true") && Contains("\"success\": true"));
  CHECK(json_number(json, "sd_energy") == Approx(4.0).epsilon(1e-12));
}

TEST_CASE("verify scales to a 200k-face grid", "[verify]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid(317, 317, V, F);
  REQUIRE(F.rows() == 2 * 316 * 316);
  const Certificate c = verify(V, F, V.leftCols(2), {{0, {0.0, 0.0}}});
  CHECK(c.injective);
  CHECK(c.boundary_edges == 4 * 316);
  CHECK(c.boundary_loops == 1);
  CHECK(c.sd_energy == Approx(4.0).epsilon(1e-12));
}

TEST_CASE("count_nonpositive_triangles agrees with verify on near-degenerate triangles", "[verify]") {
  // Points near a line: many determinants are too small for a floating-point sign.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::MatrixX2d X(300, 2);
  for (Eigen::Index v = 0; v < X.rows(); ++v) {
    const double t = unit(rng) * 1e3;
    X.row(v) << t, 0.1 * t + (v % 3 == 0 ? 0.0 : std::ldexp(unit(rng), -40));
  }
  X.row(0) << 0.5, 0.05;  // collinear in decimal, not quite in binary: too close for the filter
  X.row(1) << 1.5, 0.15;
  X.row(2) << 2.5, 0.25;
  Eigen::MatrixXi F(100, 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  for (const Eigen::MatrixXi& faces : {F, Eigen::MatrixXi(F.topRows(1))}) {
    const Certificate c = verify(faces, X);
    CHECK(count_nonpositive_triangles(faces, X) == c.flipped + c.degenerate);
  }
  // Reversing every face swaps flipped and positive; degenerate faces stay degenerate.
  Eigen::MatrixXi reversed = F;
  reversed.col(1).swap(reversed.col(2));
  const Certificate c = verify(F, X);
  CHECK(count_nonpositive_triangles(reversed, X) == static_cast<int>(F.rows()) - c.flipped);

  // nonpositive_triangles lists exactly the faces that verify, one face at a time, rejects.
  std::vector<int> rejected;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Certificate one = verify(Eigen::MatrixXi(F.row(f)), X);
    if (one.flipped + one.degenerate > 0) rejected.push_back(static_cast<int>(f));
  }
  CHECK(rejected.size() > 10);
  CHECK(rejected.size() < 90);
  CHECK(nonpositive_triangles(F, X) == rejected);
  CHECK(nonpositive_triangles(F.topRows(0), X).empty());
}

// ---- remove_flips -----------------------------------------------------------------------------
