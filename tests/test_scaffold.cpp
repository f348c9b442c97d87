// Tests of the scaffold: P ∪ S must be an injective triangulation of exactly the box, with P's
// boundary as S's inner boundary, and refined to the requested area.
#include <injective_param/init.hpp>
#include <injective_param/io.hpp>
#include <injective_param/scaffold.hpp>
#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

using namespace injective_param;

namespace {

struct Layout {
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;
  std::vector<int> loop;  // CCW boundary loop
};

double signed_area(const Eigen::MatrixX2d& X, int a, int b, int c) {
  const Eigen::Vector2d u = X.row(b) - X.row(a), v = X.row(c) - X.row(a);
  return 0.5 * (u.x() * v.y() - u.y() * v.x());
}

double mean_boundary_edge(const Layout& P) {
  double sum = 0;
  for (size_t k = 0; k < P.loop.size(); ++k)
    sum += (P.UV.row(P.loop[(k + 1) % P.loop.size()]) - P.UV.row(P.loop[k])).norm();
  return sum / static_cast<double>(P.loop.size());
}

// Star polygon with `spikes` spikes (radii 1 and 0.35), fan-triangulated from its kernel point 0.
Layout star_layout(int spikes) {
  const int nb = 2 * spikes;
  Layout P;
  P.UV.resize(nb + 1, 2);
  P.UV.row(0) << 0.0, 0.0;
  P.F.resize(nb, 3);
  for (int k = 0; k < nb; ++k) {
    const double angle = 2.0 * M_PI * k / nb, radius = k % 2 == 0 ? 1.0 : 0.35;
    P.UV.row(k + 1) << radius * std::cos(angle), radius * std::sin(angle);
    P.F.row(k) << 0, k + 1, (k + 1) % nb + 1;
    P.loop.push_back(k + 1);
  }
  return P;
}

// Comb of unit cells: a base row of `teeth * 2 - 1` cells and `teeth` teeth of height `height`,
// separated by one-cell gaps: deep, narrow concavities for the scaffold to fill.
Layout comb_layout(int teeth, int height) {
  const int W = 2 * teeth - 1, H = height + 1;
  auto in_comb = [&](int x, int y) { return y == 0 || x % 2 == 0; };
  std::vector<int> id((W + 1) * (H + 1), -1);
  auto vid = [&](int x, int y) { return y * (W + 1) + x; };
  Layout P;
  std::vector<Eigen::Vector2d> positions;
  std::vector<Eigen::Vector3i> faces;
  auto use = [&](int x, int y) {
    int& slot = id[vid(x, y)];
    if (slot < 0) {
      slot = static_cast<int>(positions.size());
      positions.emplace_back(x, y);
    }
    return slot;
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!in_comb(x, y)) continue;
      const int a = use(x, y), b = use(x + 1, y), c = use(x + 1, y + 1), d = use(x, y + 1);
      faces.emplace_back(a, b, c);
      faces.emplace_back(a, c, d);
    }
  P.UV.resize(static_cast<Eigen::Index>(positions.size()), 2);
  for (size_t k = 0; k < positions.size(); ++k) P.UV.row(k) = positions[k].transpose();
  P.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t k = 0; k < faces.size(); ++k) P.F.row(k) = faces[k].transpose();
  P.loop = analyze_topology(P.F, static_cast<int>(P.UV.rows())).boundary_loops.at(0);
  return P;
}

Layout saddle_layout() {
  const MeshData mesh = read_mesh(INJECTIVE_PARAM_DATA_DIR "/saddle.obj");
  Layout P;
  P.F = mesh.F;
  P.UV = tutte_embedding(mesh.V, mesh.F);
  P.loop = analyze_topology(mesh.F, static_cast<int>(mesh.V.rows())).boundary_loops.at(0);
  return P;
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * d)).norm();
}

// The box samples run counter-clockwise.
bool box_is_ccw(const Scaffold& S, int num_box) {
  double twice = 0;
  for (int k = 0; k < num_box; ++k) {
    const Eigen::Vector2d p = S.points.row(k), q = S.points.row((k + 1) % num_box);
    twice += p.x() * q.y() - p.y() * q.x();
  }
  return twice > 0;
}

// Every documented property of S = build_scaffold(P, contain, options).
void check_scaffold(const Layout& P, const std::vector<Eigen::Vector2d>& contain, const ScaffoldOptions& options,
                    const Scaffold& S) {
  const int n = static_cast<int>(P.UV.rows());
  const int num_box = 4 * (options.samples_per_side - 1);
  REQUIRE(S.num_mesh_vertices == n);
  REQUIRE(S.points.rows() >= num_box);
  REQUIRE(static_cast<int>(S.box_vertices.size()) == num_box);
  for (int k = 0; k < num_box; ++k) REQUIRE(S.box_vertices[k] == n + k);

  // Union P ∪ S is globally injective (exact certificate).
  const Eigen::MatrixX2d X = union_positions(P.UV, S);
  const Eigen::MatrixXi G = union_faces(P.F, S);
  const Certificate certificate = verify(G, X);
  INFO(certificate.summary());
  CHECK(certificate.injective);
  CHECK(certificate.boundary_loops == 1);

  // Box: axis-aligned, CCW samples, strictly contains P and every `contain` point.
  const Eigen::Vector2d lo = S.points.topRows(num_box).colwise().minCoeff().transpose();
  const Eigen::Vector2d hi = S.points.topRows(num_box).colwise().maxCoeff().transpose();
  CHECK(S.points(0, 0) == lo.x());
  CHECK(S.points(0, 1) == lo.y());
  for (int k = 0; k < num_box; ++k) {
    const Eigen::Vector2d p = S.points.row(k), q = S.points.row((k + 1) % num_box);
    CHECK((p.x() == q.x() || p.y() == q.y()));  // consecutive samples on one straight side
    CHECK((p.x() == lo.x() || p.x() == hi.x() || p.y() == lo.y() || p.y() == hi.y()));
  }
  CHECK(box_is_ccw(S, num_box));
  auto strictly_inside = [&](const Eigen::Vector2d& p) {
    return lo.x() < p.x() && p.x() < hi.x() && lo.y() < p.y() && p.y() < hi.y();
  };
  for (Eigen::Index f = 0; f < P.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) CHECK(strictly_inside(P.UV.row(P.F(f, c)).transpose()));
  for (const Eigen::Vector2d& p : contain) CHECK(strictly_inside(p));
  for (Eigen::Index k = num_box; k < S.points.rows(); ++k) CHECK(strictly_inside(S.points.row(k).transpose()));

  // The union covers exactly the box.
  double union_area = 0;
  for (Eigen::Index f = 0; f < G.rows(); ++f) union_area += signed_area(X, G(f, 0), G(f, 1), G(f, 2));
  const double box_area = (hi.x() - lo.x()) * (hi.y() - lo.y());
  CHECK(std::abs(union_area - box_area) <= 1e-9 * box_area);

  // Inner boundary of S is exactly P's boundary, reversed; the outer one is the box polygon.
  std::set<std::pair<int, int>> directed;
  for (Eigen::Index f = 0; f < S.faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) directed.emplace(S.faces(f, c), S.faces(f, (c + 1) % 3));
  std::set<std::pair<int, int>> boundary, expected;
  for (const auto& e : directed)
    if (!directed.count({e.second, e.first})) boundary.insert(e);
  for (int k = 0; k < num_box; ++k) expected.emplace(S.box_vertices[k], S.box_vertices[(k + 1) % num_box]);
  const size_t nb = P.loop.size();
  for (size_t k = 0; k < nb; ++k) expected.emplace(P.loop[(k + 1) % nb], P.loop[k]);
  CHECK(boundary == expected);
  const std::set<int> on_loop(P.loop.begin(), P.loop.end());
  for (Eigen::Index f = 0; f < S.faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = S.faces(f, c);
      CHECK((v >= n ? v < n + S.points.rows() : on_loop.count(v) == 1));
    }
  for (Eigen::Index k = 0; k < S.points.rows(); ++k)
    for (size_t e = 0; e < nb; ++e) {
      const Eigen::Vector2d p = S.points.row(k);
      REQUIRE(point_segment_distance(p, P.UV.row(P.loop[e]), P.UV.row(P.loop[(e + 1) % nb])) > 0);
    }

  // Faces positive, and no larger than rho·l².
  const double l = mean_boundary_edge(P);
  for (Eigen::Index f = 0; f < S.faces.rows(); ++f) {
    const double area = signed_area(X, S.faces(f, 0), S.faces(f, 1), S.faces(f, 2));
    CHECK(area > 0);
    if (std::isfinite(options.rho)) CHECK(area <= options.rho * l * l * (1 + 1e-12));
  }
  if (!std::isfinite(options.rho)) CHECK(S.points.rows() == num_box);
}

}  // namespace

TEST_CASE("scaffold of a non-convex star", "[scaffold]") {
  const Layout P = star_layout(7);
  const std::vector<Eigen::Vector2d> contain{{3.0, -0.5}};  // a target far outside P
  for (double rho : {200.0, 0.5, std::numeric_limits<double>::infinity()}) {
    ScaffoldOptions options;
    options.rho = rho;
    INFO("rho = " << rho);
    const Scaffold S = build_scaffold(P.UV, P.loop, contain, options);
    check_scaffold(P, contain, options, S);
  }
}

TEST_CASE("scaffold fills the deep narrow gaps of a comb", "[scaffold]") {
  const Layout P = comb_layout(5, 6);
  for (double rho : {200.0, 0.3, std::numeric_limits<double>::infinity()}) {
    ScaffoldOptions options;
    options.rho = rho;
    INFO("rho = " << rho);
    const Scaffold S = build_scaffold(P.UV, P.loop, {}, options);
    check_scaffold(P, {}, options, S);
    if (rho == 0.3) CHECK(S.points.rows() > 4 * (options.samples_per_side - 1));  // refinement happened
  }
}

TEST_CASE("scaffold of the Tutte layout of the saddle", "[scaffold]") {
  const Layout P = saddle_layout();
  for (double rho : {200.0, 10.0, std::numeric_limits<double>::infinity()}) {
    ScaffoldOptions options;
    options.rho = rho;
    INFO("rho = " << rho);
    const Scaffold S = build_scaffold(P.UV, P.loop, {}, options);
    check_scaffold(P, {}, options, S);
  }
}

TEST_CASE("scaffold box is box_scale times the bounding box, with the requested samples", "[scaffold]") {
  const Layout P = star_layout(5);
  ScaffoldOptions options;
  options.box_scale = 2.5;
  options.samples_per_side = 4;
  const std::vector<Eigen::Vector2d> contain{{0.0, 2.0}, {-1.5, 0.0}};
  const Scaffold S = build_scaffold(P.UV, P.loop, contain, options);
  check_scaffold(P, contain, options, S);
  Eigen::Vector2d lo = P.UV.colwise().minCoeff().transpose(), hi = P.UV.colwise().maxCoeff().transpose();
  for (const Eigen::Vector2d& p : contain) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector2d box_lo = S.points.topRows(12).colwise().minCoeff().transpose();
  const Eigen::Vector2d box_hi = S.points.topRows(12).colwise().maxCoeff().transpose();
  CHECK((box_hi - box_lo).isApprox(2.5 * (hi - lo), 1e-12));
  CHECK((box_hi + box_lo).isApprox(hi + lo, 1e-12));

  options.samples_per_side = 2;  // corners only
  const Scaffold corners = build_scaffold(P.UV, P.loop, {}, options);
  check_scaffold(P, {}, options, corners);
}

TEST_CASE("scaffold refinement stays bounded for a target far from a small layout", "[scaffold]") {
  // rho·l² alone would ask for ~10^9 points here (box side 3·10^5, l ≈ 0.75).
  const Layout P = star_layout(5);
  const std::vector<Eigen::Vector2d> contain{{1e5, 1e5}};
  const Scaffold S = build_scaffold(P.UV, P.loop, contain, ScaffoldOptions{});
  CHECK(S.points.rows() > 5000);  // still refined
  CHECK(S.points.rows() < 100000);
  const Certificate certificate = verify(union_faces(P.F, S), union_positions(P.UV, S));
  INFO(certificate.summary());
  CHECK(certificate.injective);
}

TEST_CASE("scaffold box of a sliver layout still has room on every side", "[scaffold]") {
  Layout P;
  P.UV.resize(3, 2);
  P.UV << 0, 0, 1, 0, 0.5, 1e-6;
  P.F.resize(1, 3);
  P.F << 0, 1, 2;
  P.loop = {0, 1, 2};
  for (double rho : {200.0, std::numeric_limits<double>::infinity()}) {
    ScaffoldOptions options;
    options.rho = rho;
    const Scaffold S = build_scaffold(P.UV, P.loop, {}, options);
    check_scaffold(P, {}, options, S);
    const Eigen::Vector2d size = S.points.colwise().maxCoeff() - S.points.colwise().minCoeff();
    CHECK(size.x() == Approx(3.0));
    CHECK(size.y() >= 0.01 * size.x());  // not 3e-6: flip removal needs room to move vertices
  }
}

TEST_CASE("scaffold is deterministic", "[scaffold]") {
  const Layout P = comb_layout(4, 5);
  ScaffoldOptions options;
  options.rho = 0.2;
  const Scaffold a = build_scaffold(P.UV, P.loop, {{9.0, 9.0}}, options);
  const Scaffold b = build_scaffold(P.UV, P.loop, {{9.0, 9.0}}, options);
  CHECK(a.points.rows() > 4 * (options.samples_per_side - 1));
  REQUIRE(a.points.rows() == b.points.rows());
  REQUIRE(a.faces.rows() == b.faces.rows());
  CHECK((a.points.array() == b.points.array()).all());  // bitwise, not approximately
  CHECK(a.faces == b.faces);
  CHECK(a.box_vertices == b.box_vertices);
}

TEST_CASE("scaffold refuses a box whose area overflows double instead of refining forever", "[scaffold]") {
  const Layout P = star_layout(6);
  CHECK_THROWS_WITH(build_scaffold(P.UV, P.loop, {Eigen::Vector2d(1e200, 0)}), Catch::Contains("overflows double"));
  // The union helpers refuse what does not fit the scaffold, as InputError.
  const Scaffold S = build_scaffold(P.UV, P.loop, {});
  CHECK_THROWS_AS(union_positions(P.UV.topRows(P.UV.rows() - 1), S), InputError);
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, static_cast<int>(P.UV.rows());
  CHECK_THROWS_WITH(union_faces(F, S), Catch::Contains("union_faces: face 0 has vertex " + std::to_string(P.UV.rows())));
}

TEST_CASE("scaffold rejects a boundary that is not a simple CCW polygon", "[scaffold]") {
  SECTION("self-intersecting: two boundary vertices swapped") {
    Layout P = star_layout(6);
    P.UV.row(1).swap(P.UV.row(4));
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}), InputError);
  }
  SECTION("bow tie") {
    Eigen::MatrixX2d UV(4, 2);
    UV << 0, 0, 1, 1, 1, 0, 0, 1;
    CHECK_THROWS_AS(build_scaffold(UV, {0, 1, 2, 3}, {}), InputError);
  }
  SECTION("a boundary vertex touching another boundary edge") {
    Eigen::MatrixX2d UV(6, 2);
    UV << 0, 0, 4, 0, 4, 4, 3, 4, 2, 0, 1, 4;
    CHECK_THROWS_AS(build_scaffold(UV, {0, 1, 2, 3, 4, 5}, {}), InputError);
  }
  SECTION("overlapping collinear edges") {
    Eigen::MatrixX2d UV(4, 2);
    UV << 0, 0, 4, 0, 2, 0, 2, 3;  // 0->1 runs over 2, then 1->2 goes back along it
    CHECK_THROWS_AS(build_scaffold(UV, {0, 1, 2, 3}, {}), InputError);
  }
  SECTION("two boundary vertices at one position") {
    Layout P = star_layout(6);
    P.UV.row(3) = P.UV.row(7);
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}), InputError);
  }
  SECTION("a vertex twice in the loop") {
    Layout P = star_layout(6);
    std::vector<int> loop = P.loop;
    loop.insert(loop.begin() + 5, loop[0]);
    CHECK_THROWS_AS(build_scaffold(P.UV, loop, {}), InputError);
  }
  SECTION("clockwise boundary: reflected layout") {
    Layout P = star_layout(6);
    std::reverse(P.loop.begin(), P.loop.end());
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}), InputError);
  }
  SECTION("bad ids and options") {
    Layout P = star_layout(4);
    std::vector<int> loop = P.loop;
    loop.back() = 99;
    CHECK_THROWS_AS(build_scaffold(P.UV, loop, {}), InputError);
    CHECK_THROWS_AS(build_scaffold(P.UV, {1, 2}, {}), InputError);
    ScaffoldOptions options;
    options.samples_per_side = 1;
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}, options), InputError);
    options = {};
    options.box_scale = 1.0;
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}, options), InputError);
    options = {};
    options.rho = 0;
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}, options), InputError);
    P.UV(2, 0) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(build_scaffold(P.UV, P.loop, {}), InputError);
  }
}
