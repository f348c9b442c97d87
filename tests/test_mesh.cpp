#include <injective_param/mesh.hpp>

#include <OpenMesh/Core/System/omstream.hh>
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

using namespace injective_param;
using Catch::Contains;
using Catch::StartsWith;
using Catch::Equals;

namespace {

// A 3×3 vertex grid (2×2 squares, 8 triangles) in the plane z = 0, CCW.
void grid3(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(9, 3);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) V.row(3 * j + i) << i, j, 0;
  F.resize(8, 3);
  int f = 0;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const int a = 3 * j + i, b = a + 1, c = a + 4, d = a + 3;
      F.row(f++) << a, b, c;
      F.row(f++) << a, c, d;
    }
}

}  // namespace

TEST_CASE("build_mesh keeps vertex and face order", "[mesh]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid3(V, F);
  // Faces listed in reverse, each starting at a different corner, refer to vertices out of order.
  Eigen::MatrixXi G(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Index src = F.rows() - 1 - f;
    const int shift = static_cast<int>(f % 3);
    for (int c = 0; c < 3; ++c) G(f, c) = F(src, (c + shift) % 3);
  }
  const Mesh mesh = build_mesh(V, G);
  CHECK(vertices(mesh) == V);
  CHECK(faces(mesh) == G);
  Eigen::MatrixX2d UV = V.leftCols(2) * 0.5;
  Mesh copy = mesh;
  set_texcoords(copy, UV);
  CHECK(texcoords(copy) == UV);
}

TEST_CASE("build_mesh names the face that makes the mesh non-manifold", "[mesh]") {
  Eigen::MatrixXd V(5, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  Eigen::MatrixXi F(3, 3);
  F << 0, 1, 2, 1, 0, 3, 0, 1, 4;  // edge (0, 1) in three faces
  REQUIRE_THROWS_WITH(build_mesh(V, F), Contains("face 2") && Contains("non-manifold edge") && Contains("(0, 1)"));
}

// build_mesh silences OpenMesh's error stream while it adds faces. That stream is one per process:
// builds on several threads at once must leave it as they found it (one thread's turning it back
// on between another's looking and its turning off used to leave it off for good).
TEST_CASE("build_mesh on several threads leaves OpenMesh's error stream on", "[mesh]") {
  Eigen::MatrixXd V(5, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  Eigen::MatrixXi F(3, 3);
  F << 0, 1, 2, 1, 0, 3, 0, 1, 4;  // refused at face 2
  REQUIRE(omerr().is_enabled());
  std::vector<std::thread> threads;
  std::atomic<int> refused{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 2000; ++i) {
        try {
          build_mesh(V, F);
        } catch (const InputError&) {
          ++refused;
        }
      }
    });
  for (std::thread& thread : threads) thread.join();
  CHECK(omerr().is_enabled());
  CHECK(refused > 0);
}

TEST_CASE("analyze_topology counts loops, components and Euler characteristic", "[mesh]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid3(V, F);
  const Topology disk = analyze_topology(F, 9);
  CHECK(disk.is_disk());
  CHECK(disk.why_not_disk().empty());
  CHECK(disk.num_edges == 16);
  CHECK(disk.euler_characteristic == 1);
  REQUIRE(disk.boundary_loops.size() == 1);
  CHECK(disk.boundary_loops[0] == std::vector<int>{0, 1, 2, 5, 8, 7, 6, 3});  // CCW, as its faces run
  // Each consecutive pair of `loop` (the last with the first) is an edge of exactly one face of T.
  auto walks_boundary_edges = [](const Eigen::MatrixXi& T, const std::vector<int>& loop) {
    for (size_t k = 0; k < loop.size(); ++k) {
      const int a = loop[k], b = loop[(k + 1) % loop.size()];
      int faces = 0;
      for (Eigen::Index f = 0; f < T.rows(); ++f)
        for (int c = 0; c < 3; ++c)
          faces += (T(f, c) == a && T(f, (c + 1) % 3) == b) || (T(f, c) == b && T(f, (c + 1) % 3) == a);
      if (faces != 1) return false;
    }
    return true;
  };

  SECTION("closed tetrahedron") {
    Eigen::MatrixXi T(4, 3);
    T << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
    const Topology t = analyze_topology(T, 4);
    CHECK(t.num_boundary_loops == 0);
    CHECK(t.euler_characteristic == 2);
    CHECK(!t.is_disk());
    CHECK_THAT(t.why_not_disk(), Contains("no boundary") && Contains("Euler characteristic 2"));
  }
  SECTION("annulus: the grid without its centre vertex's faces") {
    Eigen::MatrixXd V5(16, 3);
    Eigen::MatrixXi A(16, 3);
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) V5.row(4 * j + i) << i, j, 0;
    int f = 0;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        if (i == 1 && j == 1) continue;
        const int a = 4 * j + i, b = a + 1, c = a + 5, d = a + 4;
        A.row(f++) << a, b, c;
        A.row(f++) << a, c, d;
      }
    const Topology t = analyze_topology(A, 16);
    CHECK(t.num_boundary_loops == 2);
    CHECK(t.euler_characteristic == 0);
    CHECK_THAT(t.why_not_disk(), Contains("2 boundary loops"));
  }
  SECTION("two components") {
    Eigen::MatrixXi T(2, 3);
    T << 0, 1, 2, 3, 4, 5;
    const Topology t = analyze_topology(T, 6);
    CHECK(t.num_components == 2);
    CHECK_THAT(t.why_not_disk(), Contains("2 connected components"));
  }
  SECTION("bowtie vertex") {
    Eigen::MatrixXi T(2, 3);
    T << 0, 1, 2, 0, 3, 4;
    const Topology t = analyze_topology(T, 5);
    CHECK(t.num_nonmanifold_vertices == 1);
    CHECK(t.first_nonmanifold_vertex == 0);
    CHECK_THAT(t.why_not_disk(), Contains("non-manifold vertex") && Contains("vertex 0"));
  }
  SECTION("inconsistent orientation") {
    Eigen::MatrixXi T(2, 3);
    T << 0, 1, 2, 0, 1, 3;
    const Topology t = analyze_topology(T, 4);
    CHECK(t.num_misoriented_edges == 1);
    CHECK_THAT(t.why_not_disk(), Contains("opposite orientation") && Contains("(0, 1)"));
  }
  SECTION("one face wound the wrong way is named as that alone") {
    // Face 0 = (0, 1, 4) has boundary edge (0, 1): reversed, it breaks the loop's direction there.
    for (const int f : {0, 1}) {
      Eigen::MatrixXi T = F;
      std::swap(T(f, 1), T(f, 2));
      const Topology t = analyze_topology(T, 9);
      CHECK(t.num_misoriented_edges == 2);
      CHECK(t.num_nonmanifold_vertices == 0);
      REQUIRE(t.num_boundary_loops == 1);
      CHECK(t.boundary_loops[0].size() == 8);
      CHECK(walks_boundary_edges(T, t.boundary_loops[0]));
      CHECK(t.euler_characteristic == 1);
      // Face 0 disagrees with faces 1 and 3 on (0, 4) and (1, 4); face 1 with faces 0 and 4 on
      // (0, 4) and (3, 4).
      CHECK_THAT(t.why_not_disk(), Equals("not a topological disk: 2 edge(s) whose two faces have opposite "
                                          "orientation, first (0, 4)"));
    }
  }
  SECTION("beside a misoriented component, a consistent one keeps its loop's direction") {
    Eigen::MatrixXi T(F.rows() + 2, 3);
    T.topRows(F.rows()) = F;
    T.bottomRows(2) << 9, 10, 11, 9, 10, 12;  // two faces disagreeing on (9, 10)
    const Topology t = analyze_topology(T, 13);
    CHECK(t.num_misoriented_edges == 1);
    REQUIRE(t.num_boundary_loops == 2);
    CHECK(t.boundary_loops[0] == std::vector<int>{0, 1, 2, 5, 8, 7, 6, 3});
    CHECK(walks_boundary_edges(T, t.boundary_loops[1]));
  }
  SECTION("a Moebius strip: one boundary loop, Euler characteristic 0") {
    // Four squares in a band, the last glued to the first with a half twist: bottom row 0..3, top
    // row 5..8, and column 4 is column 0 flipped (its bottom is 5, its top 0; vertex 4 is unused).
    // The faces disagree only across the glued edge (0, 5).
    Eigen::MatrixXi T(8, 3);
    auto bottom = [](int i) { return i == 4 ? 5 : i; };
    auto top = [](int i) { return i == 4 ? 0 : 5 + i; };
    for (int i = 0; i < 4; ++i) {
      T.row(2 * i) << bottom(i), bottom(i + 1), top(i + 1);
      T.row(2 * i + 1) << bottom(i), top(i + 1), top(i);
    }
    const Topology t = analyze_topology(T, 9);
    CHECK(t.num_misoriented_edges == 1);
    CHECK(t.num_nonmanifold_vertices == 0);
    REQUIRE(t.num_boundary_loops == 1);
    CHECK(t.boundary_loops[0].size() == 8);
    CHECK(walks_boundary_edges(T, t.boundary_loops[0]));
    CHECK(t.euler_characteristic == 0);
  }
  SECTION("a face index out of range, or a face matrix of another width, is an InputError") {
    Eigen::MatrixXi T(2, 3);
    T << 0, 1, 2, 1, 3, 7;
    CHECK_THROWS_WITH(analyze_topology(T, 4), Contains("face 1") && Contains("vertex index 7 out of range"));
    T(1, 2) = -1;
    CHECK_THROWS_WITH(analyze_topology(T, 4), Contains("vertex index -1 out of range"));
    CHECK_THROWS_WITH(analyze_topology(Eigen::MatrixXi::Zero(2, 2), 4), Contains("3 columns"));
  }
  SECTION("a face given twice, in either orientation, is named") {
    Eigen::MatrixXi T(4, 3);
    T << 0, 1, 2, 1, 3, 2, 2, 1, 0, 1, 3, 2;  // face 2 repeats face 0 reversed, face 3 repeats face 1
    const Topology t = analyze_topology(T, 4);
    CHECK(t.num_duplicate_faces == 2);
    CHECK(t.first_duplicate_face[0] == 0);
    CHECK(t.first_duplicate_face[1] == 2);
    CHECK_FALSE(t.is_disk());
    CHECK_THAT(t.why_not_disk(), StartsWith("not a topological disk: 2 face(s) with the same three corners as an "
                                            "earlier face, first face 2 (repeats face 0)"));
    T.row(2) << 0, 2, 3;  // no longer a repeat
    CHECK(analyze_topology(T, 4).num_duplicate_faces == 1);
  }
}

TEST_CASE("validate_disk_mesh names bad vertices and faces", "[mesh]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid3(V, F);
  CHECK(validate_disk_mesh(V, F).empty());

  SECTION("non-finite coordinate") {
    V(5, 1) = std::numeric_limits<double>::quiet_NaN();
    REQUIRE_THROWS_WITH(validate_disk_mesh(V, F), Contains("vertex 5") && Contains("non-finite"));
    V(5, 1) = std::numeric_limits<double>::infinity();
    REQUIRE_THROWS_WITH(validate_disk_mesh(V, F), Contains("vertex 5"));
  }
  SECTION("zero-area face") {
    V.row(1) << 0.5, 0.5, 0;  // face 0 = (0, 1, 4) becomes collinear
    REQUIRE_THROWS_WITH(validate_disk_mesh(V, F), Contains("zero 3D area") && Contains("face 0"));
  }
  SECTION("scales at both ends of the supported range, and beyond") {
    // (solve at both ends: test_solve.cpp)
    CHECK(validate_disk_mesh(1e12 * V, F).empty());
    CHECK(validate_disk_mesh(1e-12 * V, F).empty());
    REQUIRE_THROWS_WITH(validate_disk_mesh(1e26 * V, F), Contains("vertex 1") && Contains("supported range"));
    REQUIRE_THROWS_WITH(validate_disk_mesh(1e-26 * V, F), Contains("extent") && Contains("supported range"));
    // The extent is that of the faces: a far vertex of no face does not make a tiny mesh usable.
    Eigen::MatrixXd W(10, 3);
    W << 1e-26 * V, Eigen::RowVector3d(1, 1, 1);
    REQUIRE_THROWS_WITH(validate_disk_mesh(W, F), Contains("extent"));
    // Far from the origin every vertex rounds to one point: no scale would help, so none is asked.
    const Eigen::MatrixXd far = (V.rowwise() + Eigen::RowVector3d(1e20, 1e20, 1e20)).eval();
    REQUIRE_THROWS_WITH(validate_disk_mesh(far, F),
                        Contains("every vertex of a face is at the same point (1e+20, 1e+20, 1e+20)") && !Contains("scale it up"));
  }
  SECTION("empty") {
    REQUIRE_THROWS_WITH(validate_disk_mesh(V, Eigen::MatrixXi(0, 3)), Contains("no faces"));
    REQUIRE_THROWS_WITH(validate_disk_mesh(Eigen::MatrixXd(0, 3), F), Contains("no vertices"));
  }
  SECTION("index out of range") {
    F(3, 2) = 9;
    REQUIRE_THROWS_WITH(validate_disk_mesh(V, F), Contains("face 3") && Contains("out of range"));
  }
  SECTION("unreferenced vertex keeps its index, with a warning") {
    Eigen::MatrixXd W(10, 3);
    W << V, Eigen::RowVector3d(5, 5, 5);
    const auto warnings = validate_disk_mesh(W, F);
    REQUIRE(warnings.size() == 1);
    CHECK_THAT(warnings[0], Contains("vertex 9"));
  }
  SECTION("not a disk") {
    Eigen::MatrixXi two(2, 3);
    two << 0, 1, 2, 5, 6, 7;
    REQUIRE_THROWS_WITH(validate_disk_mesh(V, two), Contains("2 connected components"));
  }
}

TEST_CASE("shortest_decimal spells a bound as a reader writes it", "[mesh]") {
  CHECK(shortest_decimal(1e25) == "1e25");
  CHECK(shortest_decimal(1e100) == "1e100");
  CHECK(shortest_decimal(1e-9) == "1e-9");
  CHECK(shortest_decimal(1e-25) == "1e-25");
  CHECK(shortest_decimal(0.02) == "0.02");
  CHECK(shortest_decimal(1.2345678e25) == "1.2345678e25");  // every digit that reads back
  CHECK(supported_range("|x|", largest_coordinate) == "the supported range (|x| <= 1e25)");
}

TEST_CASE("validate_constraints rejects meaningless constraint sets", "[mesh]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid3(V, F);
  ConstraintMap ok{{0, {0, 0}}, {1, {1, 0}}, {4, {1, 1}}};  // face 0 = (0, 1, 4), CCW targets
  CHECK_NOTHROW(validate_constraints(F, 9, ok));
  // The shapes it reads, checked before reading them (a 2-column F was read past its end).
  CHECK_THROWS_WITH(validate_constraints(F.leftCols(2), 9, ok), Contains("3 columns"));
  CHECK_THROWS_WITH(validate_constraints(F, 4, ok), Contains("out of range"));
  CHECK_THROWS_WITH(validate_for_solve(V.leftCols(2), F, ok), Contains("3 columns"));
  CHECK_THROWS_WITH(vertices_in_faces(F, -1), Contains("negative vertex count"));
  CHECK_THROWS_WITH(vertices_in_faces(F.leftCols(2), 9), Contains("3 columns"));
  Eigen::MatrixXd holed = V;
  holed(1, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(build_mesh(holed, F), Contains("vertex 1 has a non-finite coordinate"));

  ConstraintMap same{{2, {0.25, 0.5}}, {7, {0.25, 0.5}}};
  REQUIRE_THROWS_WITH(validate_constraints(F, 9, same), Contains("vertices 2 and 7"));
  ConstraintMap range{{9, {0, 0}}};
  REQUIRE_THROWS_WITH(validate_constraints(F, 9, range), Contains("index 9 out of range"));
  ConstraintMap nan{{3, {0, std::numeric_limits<double>::quiet_NaN()}}};
  REQUIRE_THROWS_WITH(validate_constraints(F, 9, nan), Contains("vertex 3") && Contains("not finite"));
  ConstraintMap huge{{3, {0, 1e26}}};
  REQUIRE_THROWS_WITH(validate_constraints(F, 9, huge), Contains("vertex 3") && Contains("supported range"));
  ConstraintMap isolated{{9, {7, 7}}};  // vertex 9 exists (10 vertices) but is in no face
  REQUIRE_THROWS_WITH(validate_constraints(F, 10, isolated), Contains("vertex 9") && Contains("no face"));

}

TEST_CASE("validate_for_solve refuses faces constrained clockwise and layouts below double precision or a finite energy", "[mesh]") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  grid3(V, F);  // 2 units across
  // Targets spanning too little: the energy would overflow, or the layout between them would be
  // below double precision (one ulp apart: P0's boundary collapsed onto itself). `check` verifies
  // any layout exactly, so only solve() asks: validate_constraints takes them.
  ConstraintMap tiny{{0, {0, 0}}, {8, {1e-100, 1e-100}}};
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, tiny), Contains("span only 1e-100") && Contains("1e-25"));
  CHECK_NOTHROW(validate_constraints(F, 9, tiny));
  ConstraintMap ulp{{0, {1, 1}}, {8, {std::nextafter(1.0, 2.0), 1}}};
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, ulp), Contains("span only 2.22e-16 at 1 from the origin"));
  CHECK_NOTHROW(validate_constraints(F, 9, ulp));
  ConstraintMap neither{{0, {1e20, 1e20}}, {8, {1e20 + 1e12, 1e20}}};  // 1e-8 of the distance: enough
  CHECK_NOTHROW(validate_for_solve(V, F, neither));
  ConstraintMap small{{0, {0, 0}}, {8, {1e-20, 1e-20}}};  // small, but near the origin: fine
  CHECK_NOTHROW(validate_for_solve(V, F, small));
  ConstraintMap far_and_small{{0, {1e10, 0}}, {8, {1e10, 1e-26}}};
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, far_and_small),
                      Contains("move them nearer the origin; and at least 1e-25: scale them up"));
  // One target keeps the mesh's own size: it must not be 1e9 times that far from the origin.
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, ConstraintMap{{4, {1e15, 1e15}}}),
                      Contains("vertex 4") && Contains("mesh's size, 2"));
  CHECK_NOTHROW(validate_for_solve(V, F, ConstraintMap{{4, {1e8, 1e8}}}));
  CHECK_NOTHROW(validate_for_solve(V, F, ConstraintMap{}));
  // A face constrained counter-clockwise but flat to rounding: its energy would overflow.
  ConstraintMap thin{{0, {0, 0}}, {1, {1, 0}}, {4, {0.5, 1e-300}}};
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, thin), Contains("face 0") && Contains("zero area to rounding"));
  CHECK_NOTHROW(validate_constraints(F, 9, thin));
  ConstraintMap sliver{{0, {0, 0}}, {1, {1, 0}}, {4, {0.5, 1e-12}}};  // thin, but 100 times the bound
  CHECK_NOTHROW(validate_for_solve(V, F, sliver));
  // A face constrained clockwise or exactly flat: no flip-free layout meets it, so solve refuses it
  // (check verifies a layout against it all the same, and finds it not injective).
  ConstraintMap cw{{0, {0, 0}}, {1, {1, 1}}, {4, {1, 0}}};
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, cw), Contains("face 0") && Contains("clockwise"));
  CHECK_NOTHROW(validate_constraints(F, 9, cw));
  ConstraintMap flat{{0, {0, 0}}, {1, {1, 1}}, {4, {2, 2}}};
  REQUIRE_THROWS_WITH(validate_for_solve(V, F, flat), Contains("face 0") && Contains("collinear"));
  CHECK_NOTHROW(validate_constraints(F, 9, flat));
}
