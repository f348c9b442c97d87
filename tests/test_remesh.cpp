// Tests of the scaffold remesher (remesh.hpp) on a hand-made disk P and a hand-made scaffold ring.
#include <injective_param/remesh.hpp>

#include <injective_param/mesh.hpp>
#include <injective_param/scaffold.hpp>
#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>


#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <utility>
#include <vector>

using namespace injective_param;

namespace {

constexpr int K = 32;        // vertices per ring (P and scaffold)
constexpr int R = 3;         // rings of P around its centre
constexpr int J = 4;         // scaffold bands between P's boundary and the box
constexpr double kBox = 3;   // half-size of the box
const int n = 1 + R * K;     // P's vertices

int ring(int i, int k) { return 1 + (i - 1) * K + ((k % K) + K) % K; }  // P's ring i = 1..R
int bnd(int k) { return ring(R, k); }                                   // P's boundary vertex k
// Scaffold vertex of ring j = 1..J (J = box) in union numbering: box rows first.
int sring(int j, int k) {
  k = ((k % K) + K) % K;
  return j == J ? n + k : n + K + (j - 1) * K + k;
}
const std::vector<int> kEars = {4, 12, 20, 28};  // concave boundary vertices, each under an ear of S

double angle(int k) { return 2 * M_PI * k / K; }

struct Fixture {
  Eigen::MatrixXi F;  // P's faces
  Eigen::MatrixX2d UV;
  Scaffold S;

  Fixture() {
    // P: polar grid, radii i/R, boundary at radius 1 except the concave ear vertices at 0.8.
    UV.resize(n, 2);
    UV.row(0) << 0, 0;
    for (int i = 1; i <= R; ++i)
      for (int k = 0; k < K; ++k) {
        double r = static_cast<double>(i) / R;
        if (i == R && std::count(kEars.begin(), kEars.end(), k)) r = 0.8;
        UV.row(ring(i, k)) << r * std::cos(angle(k)), r * std::sin(angle(k));
      }
    std::vector<std::array<int, 3>> f;
    for (int k = 0; k < K; ++k) f.push_back({0, ring(1, k), ring(1, k + 1)});
    for (int i = 1; i < R; ++i)
      for (int k = 0; k < K; ++k) {
        f.push_back({ring(i, k), ring(i + 1, k), ring(i + 1, k + 1)});
        f.push_back({ring(i, k), ring(i + 1, k + 1), ring(i, k + 1)});
      }
    F = to_matrix(f);

    // S: rings interpolating from the unit circle to the box; quads split with alternating
    // diagonals, so interior valences alternate between 4 and 8 (poor on purpose).
    S.num_mesh_vertices = n;
    S.points.resize(K * J, 2);
    for (int j = 1; j <= J; ++j)
      for (int k = 0; k < K; ++k) {
        const double c = std::cos(angle(k)), s = std::sin(angle(k));
        const double to_box = kBox / std::max(std::abs(c), std::abs(s));
        const double t = static_cast<double>(j) / J, r = (1 - t) + t * to_box;
        S.points.row(sring(j, k) - n) << r * c, r * s;
      }
    for (int k = 0; k < K; ++k) S.box_vertices.push_back(n + k);
    std::vector<std::array<int, 3>> g;
    const auto id = [](int j, int k) { return j == 0 ? bnd(k) : sring(j, k); };
    for (int j = 0; j < J; ++j)
      for (int k = 0; k < K; ++k) {
        const int a = id(j, k), b = id(j + 1, k), c = id(j + 1, k + 1), d = id(j, k + 1);
        if (j == 0 && (std::count(kEars.begin(), kEars.end(), k) ||
                       std::count(kEars.begin(), kEars.end(), k + 1)))
          continue;  // the cells around an ear are triangulated below
        if ((j + k) % 2 == 0) {
          g.push_back({a, b, c});
          g.push_back({a, c, d});
        } else {
          g.push_back({a, b, d});
          g.push_back({b, c, d});
        }
      }
    for (int q : kEars) {
      // The ear (b_{q+1}, b_q, b_{q-1}) has the interior edge b_{q-1} b_{q+1} between two of P's
      // boundary vertices: the kind of edge the remesher must split.
      const int o0 = sring(1, q - 1), o1 = sring(1, q), o2 = sring(1, q + 1);
      g.push_back({bnd(q - 1), o0, o1});
      g.push_back({bnd(q + 1), bnd(q), bnd(q - 1)});
      g.push_back({bnd(q - 1), o1, o2});
      g.push_back({bnd(q - 1), o2, bnd(q + 1)});
    }
    S.faces = to_matrix(g);
  }

  // Simulates step 4: four consecutive boundary vertices pushed far out, across two scaffold rings.
  void move_boundary() {
    for (int k = 0; k < 4; ++k) UV.row(bnd(k)) *= 2.2;
  }

  static Eigen::MatrixXi to_matrix(const std::vector<std::array<int, 3>>& f) {
    Eigen::MatrixXi M(static_cast<Eigen::Index>(f.size()), 3);
    for (std::size_t i = 0; i < f.size(); ++i) M.row(static_cast<Eigen::Index>(i)) << f[i][0], f[i][1], f[i][2];
    return M;
  }
};

Eigen::MatrixX2d positions(const Eigen::MatrixX2d& UV, const Scaffold& S) {
  Eigen::MatrixX2d X(UV.rows() + S.points.rows(), 2);
  X << UV, S.points;
  return X;
}

Eigen::MatrixXi stack(const Eigen::MatrixXi& F, const Eigen::MatrixXi& G) {
  Eigen::MatrixXi U(F.rows() + G.rows(), 3);
  U << F, G;
  return U;
}

using Directed = std::set<std::pair<int, int>>;

Directed directed_edges(const Eigen::MatrixXi& F) {
  Directed d;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) d.insert({F(f, k), F(f, (k + 1) % 3)});
  return d;
}

// Directed edges without a reverse twin, i.e. boundary edges in face orientation.
Directed boundary_edges(const Eigen::MatrixXi& F) {
  const Directed d = directed_edges(F);
  Directed b;
  for (const auto& e : d)
    if (!d.count({e.second, e.first})) b.insert(e);
  return b;
}

Directed inner(const Directed& d, int n) {
  Directed r;
  for (const auto& e : d)
    if (e.first < n && e.second < n) r.insert(e);
  return r;
}

Directed reversed(const Directed& d) {
  Directed r;
  for (const auto& e : d) r.insert({e.second, e.first});
  return r;
}

// Interior (two-sided) undirected edges of F, as (a < b).
std::vector<std::pair<int, int>> interior_edges(const Eigen::MatrixXi& F) {
  const Directed d = directed_edges(F);
  std::vector<std::pair<int, int>> r;
  for (const auto& e : d)
    if (e.first < e.second && d.count({e.second, e.first})) r.push_back(e);
  return r;
}

double mean_edge_length(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X) {
  std::set<std::pair<int, int>> u;
  for (const auto& e : directed_edges(F)) u.insert({std::min(e.first, e.second), std::max(e.first, e.second)});
  double sum = 0;
  for (const auto& e : u) sum += (X.row(e.first) - X.row(e.second)).norm();
  return sum / static_cast<double>(u.size());
}

// Mean |valence − 6| over the vertices strictly inside S (ids after the box rows).
double valence_deviation(const Scaffold& S) {
  std::map<int, std::set<int>> nbr;
  for (const auto& e : directed_edges(S.faces)) {
    nbr[e.first].insert(e.second);
    nbr[e.second].insert(e.first);
  }
  const int first_free = S.num_mesh_vertices + static_cast<int>(S.box_vertices.size());
  double sum = 0;
  int count = 0;
  for (const auto& v : nbr)
    if (v.first >= first_free) {
      sum += std::abs(static_cast<double>(v.second.size()) - 6);
      ++count;
    }
  return count ? sum / count : 0;
}

// Total area of S's inverted triangles.
double inverted_area(const Scaffold& S, const Eigen::MatrixX2d& UV) {
  const Eigen::MatrixX2d X = positions(UV, S);
  double sum = 0;
  for (Eigen::Index f = 0; f < S.faces.rows(); ++f) {
    const Eigen::RowVector2d a = X.row(S.faces(f, 0)), b = X.row(S.faces(f, 1)), c = X.row(S.faces(f, 2));
    const double area = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    if (area < 0) sum -= area;
  }
  return sum;
}

int nonpositive(const Scaffold& S, const Eigen::MatrixX2d& UV) {
  const Certificate c = verify(S.faces, positions(UV, S));
  return c.flipped + c.degenerate;
}

// The properties every output must have, whatever the layout.
void check_structure(const Eigen::MatrixXi& F, const Scaffold& in, const Scaffold& out) {
  const int n = in.num_mesh_vertices;
  // Box: same ids, bit-identical positions.
  const Eigen::Index B = static_cast<Eigen::Index>(in.box_vertices.size());
  CHECK(out.box_vertices == in.box_vertices);
  REQUIRE(out.points.rows() >= B);
  CHECK((out.points.topRows(B).array() == in.points.topRows(B).array()).all());
  CHECK(out.num_mesh_vertices == n);

  // Inner boundary: exactly P's boundary edges, traversed against P's orientation; box boundary kept.
  const Directed b_in = boundary_edges(in.faces), b_out = boundary_edges(out.faces);
  const Directed p_boundary = boundary_edges(F);
  CHECK(inner(b_out, n) == reversed(p_boundary));
  CHECK(inner(b_out, n) == inner(b_in, n));
  Directed box_in, box_out;
  for (const auto& e : b_in)
    if (e.first >= n) box_in.insert(e);
  for (const auto& e : b_out)
    if (e.first >= n) box_out.insert(e);
  CHECK(box_out == box_in);
  CHECK(b_out.size() == b_in.size());

  // P ∪ S is still a triangulated disk, every scaffold point used (compact numbering).
  const int N = n + static_cast<int>(out.points.rows());
  REQUIRE(out.faces.minCoeff() >= 0);
  REQUIRE(out.faces.maxCoeff() < N);
  const Topology t = analyze_topology(stack(F, out.faces), N);
  CHECK(t.is_disk());
  CHECK(t.num_referenced_vertices == N);

  // No interior edge of S joins two of P's boundary vertices.
  int pinned = 0;
  for (const auto& e : interior_edges(out.faces))
    if (e.first < n && e.second < n) ++pinned;
  CHECK(pinned == 0);
}

// Sends P's boundary vertex k through the middle of P to the far side of its boundary.
void send_across(Fixture& fx, int k) { fx.UV.row(bnd(k)) *= -1.3; }

}  // namespace

TEST_CASE("fixture: P and S form a valid injective layout with ears", "[remesh]") {
  Fixture fx;
  const Certificate c = verify(stack(fx.F, fx.S.faces), positions(fx.UV, fx.S));
  REQUIRE(c.injective);
  int pinned = 0;
  for (const auto& e : interior_edges(fx.S.faces))
    if (e.first < n && e.second < n) ++pinned;
  REQUIRE(pinned == static_cast<int>(kEars.size()));
  REQUIRE(valence_deviation(fx.S) > 1.5);
}

TEST_CASE("remesh after a large boundary move keeps the boundaries and improves the scaffold", "[remesh]") {
  Fixture fx;
  fx.move_boundary();
  const Scaffold in = fx.S;
  const int flips_in = nonpositive(in, fx.UV);
  REQUIRE(flips_in >= 4);  // the move really crushed scaffold triangles
  const double L = mean_edge_length(in.faces, positions(fx.UV, in));
  const double dev_in = valence_deviation(in);
  const double inverted_in = inverted_area(in, fx.UV);

  RemeshOptions opts;
  const StageStats st = remesh_scaffold(fx.UV, fx.S, opts);
  const Scaffold& out = fx.S;
  check_structure(fx.F, in, out);

  CHECK(st.stage == "remesh");
  CHECK(st.iterations == opts.iterations);
  CHECK(st.history.size() == static_cast<std::size_t>(opts.iterations));
  CHECK(st.history.back() == out.faces.rows());
  CHECK(st.flips_before == flips_in);
  CHECK(st.flips_after == nonpositive(out, fx.UV));
  CHECK(!st.stopped_by_time);

  const double dev_out = valence_deviation(out);
  const Eigen::MatrixX2d X = positions(fx.UV, out);
  const auto edges = interior_edges(out.faces);
  int in_band = 0;
  for (const auto& e : edges) {
    const double l = (X.row(e.first) - X.row(e.second)).norm();
    if (l >= opts.collapse_ratio * L && l <= opts.split_ratio * L) ++in_band;
  }
  INFO("flips " << flips_in << " -> " << st.flips_after << ", valence deviation " << dev_in << " -> "
                << dev_out << ", " << in_band << "/" << edges.size() << " interior edges in band, faces "
                << in.faces.rows() << " -> " << out.faces.rows() << ", " << st.seconds << " s");

  // Valences closer to 6 inside S.
  CHECK(dev_out < dev_in);
  // Interior edge lengths mostly within the target band (L never grew: S stays small here).
  CHECK(in_band >= 0.9 * static_cast<double>(edges.size()));
  CHECK(out.faces.rows() <= opts.max_faces_factor * in.faces.rows());
  // Splits keep the inverted area and every other step may only shrink it; smoothing should
  // actually untangle part of a fold this small.
  CHECK(inverted_area(out, fx.UV) < inverted_in);
}

TEST_CASE("remesh of an unflipped scaffold keeps every triangle positive", "[remesh]") {
  Fixture fx;
  const Scaffold in = fx.S;
  const StageStats st = remesh_scaffold(fx.UV, fx.S);
  check_structure(fx.F, in, fx.S);
  CHECK(st.flips_before == 0);
  CHECK(st.flips_after == 0);
  const Certificate s = verify(fx.S.faces, positions(fx.UV, fx.S));
  CHECK(s.flipped == 0);
  CHECK(s.degenerate == 0);
  const Certificate u = verify(stack(fx.F, fx.S.faces), positions(fx.UV, fx.S));
  CHECK(u.injective);
  CHECK(valence_deviation(fx.S) < valence_deviation(in));
}

TEST_CASE("remesh is deterministic", "[remesh]") {
  Fixture a, b;
  a.move_boundary();
  b.move_boundary();
  const StageStats sa = remesh_scaffold(a.UV, a.S);
  const StageStats sb = remesh_scaffold(b.UV, b.S);
  REQUIRE(a.S.points.rows() == b.S.points.rows());
  REQUIRE(a.S.faces.rows() == b.S.faces.rows());
  CHECK((a.S.points.array() == b.S.points.array()).all());
  CHECK((a.S.faces.array() == b.S.faces.array()).all());
  CHECK(sa.history == sb.history);
  CHECK(sa.flips_after == sb.flips_after);
}

TEST_CASE("remesh with an expired control returns at once and leaves S untouched", "[remesh]") {
  Fixture fx;
  fx.move_boundary();
  const Scaffold in = fx.S;
  StageControl control;
  control.deadline = StageControl::Clock::now();
  const auto start = std::chrono::steady_clock::now();
  const StageStats st = remesh_scaffold(fx.UV, fx.S, {}, control);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(seconds < 0.5);
  CHECK(st.stopped_by_time);
  CHECK(st.iterations == 0);
  CHECK(st.flips_before == st.flips_after);
  CHECK((fx.S.points.array() == in.points.array()).all());
  CHECK((fx.S.faces.array() == in.faces.array()).all());
}

TEST_CASE("remesh rejects a scaffold whose box is not in the first rows", "[remesh]") {
  Fixture fx;
  fx.S.box_vertices.back() = n + K;  // a ring-1 point
  CHECK_THROWS_AS(remesh_scaffold(fx.UV, fx.S), InputError);
}

TEST_CASE("remesh keeps the structure when P's boundary self-intersects", "[remesh]") {
  // No scaffold can be flip-free here; the remesher must still hand back a valid annulus.
  Fixture fx;
  for (int k = 0; k < 3; ++k) send_across(fx, k);
  const Scaffold in = fx.S;
  REQUIRE(!verify(fx.F, fx.UV).simple_boundary);
  const StageStats st = remesh_scaffold(fx.UV, fx.S);
  check_structure(fx.F, in, fx.S);
  CHECK(st.flips_after == nonpositive(fx.S, fx.UV));
  CHECK(st.flips_after > 0);
  CHECK(inverted_area(fx.S, fx.UV) <= inverted_area(in, fx.UV) * (1 + 1e-12));
}

TEST_CASE("remesh bounds the scaffold's growth", "[remesh]") {
  Fixture fx;
  fx.move_boundary();
  const Scaffold in = fx.S;
  RemeshOptions opts;
  // Targets far below the box edges (which can never be split): unbounded "split while long"
  // would never end next to them.
  opts.split_ratio = 0.5;
  opts.collapse_ratio = 0.1;
  opts.max_faces_factor = 2;
  const StageStats st = remesh_scaffold(fx.UV, fx.S, opts);
  check_structure(fx.F, in, fx.S);
  REQUIRE(st.history.size() == 10);
  const double cap = opts.max_faces_factor * static_cast<double>(in.faces.rows());
  const double peak = *std::max_element(st.history.begin(), st.history.end());
  // One split may pass the cap, and the pinned (ear) edges are split regardless of it.
  CHECK(peak <= cap + 2 + 2 * static_cast<double>(kEars.size()));
  CHECK(peak >= cap);  // the cap was reached: the targets really asked for more
  CHECK(inverted_area(fx.S, fx.UV) <= inverted_area(in, fx.UV) * (1 + 1e-12));
}

namespace {

// A star-shaped polar grid (five arms: concave pockets whose Delaunay scaffold has chords between
// boundary vertices), with its CGAL scaffold.
struct Star {
  static constexpr int kRing = 40, kRings = 3;
  Eigen::MatrixXi F;
  Eigen::MatrixX2d UV;
  std::vector<int> loop;
  Scaffold S;

  Star() {
    const int nv = 1 + kRings * kRing;
    const auto id = [](int i, int k) { return 1 + (i - 1) * kRing + ((k % kRing) + kRing) % kRing; };
    UV.resize(nv, 2);
    UV.row(0) << 0, 0;
    for (int i = 1; i <= kRings; ++i)
      for (int k = 0; k < kRing; ++k) {
        const double a = 2 * M_PI * k / kRing, r = (1 + 0.5 * std::cos(5 * a)) * i / kRings;
        UV.row(id(i, k)) << r * std::cos(a), r * std::sin(a);
      }
    std::vector<std::array<int, 3>> f;
    for (int k = 0; k < kRing; ++k) f.push_back({0, id(1, k), id(1, k + 1)});
    for (int i = 1; i < kRings; ++i)
      for (int k = 0; k < kRing; ++k) {
        f.push_back({id(i, k), id(i + 1, k), id(i + 1, k + 1)});
        f.push_back({id(i, k), id(i + 1, k + 1), id(i, k + 1)});
      }
    F = Fixture::to_matrix(f);
    for (int k = 0; k < kRing; ++k) loop.push_back(id(kRings, k));
    S = build_scaffold(UV, loop, {});
  }

  // The tip of one arm and its neighbours pulled far out and sideways, across the scaffold.
  void move_arm() {
    for (int k = -2; k <= 2; ++k) {
      const int v = loop[static_cast<std::size_t>((k + kRing) % kRing)];
      UV.row(v) = UV.row(v) * 2.0 + Eigen::RowVector2d(0, 0.8);
    }
  }
};

int pinned_edges(const Scaffold& S) {
  int pinned = 0;
  for (const auto& e : interior_edges(S.faces))
    if (e.first < S.num_mesh_vertices && e.second < S.num_mesh_vertices) ++pinned;
  return pinned;
}

}  // namespace

TEST_CASE("remesh of a CGAL scaffold around a star, before and after a large move", "[remesh]") {
  Star star;
  REQUIRE(verify(union_faces(star.F, star.S), union_positions(star.UV, star.S)).injective);
  REQUIRE(pinned_edges(star.S) > 0);  // the pockets really have chords between boundary vertices

  SECTION("unmoved: stays flip-free") {
    const Scaffold in = star.S;
    const StageStats st = remesh_scaffold(star.UV, star.S);
    check_structure(star.F, in, star.S);
    CHECK(st.flips_before == 0);
    CHECK(st.flips_after == 0);
    CHECK(verify(union_faces(star.F, star.S), union_positions(star.UV, star.S)).injective);
  }
  SECTION("moved: structure kept, flips counted") {
    star.move_arm();
    const Scaffold in = star.S;
    const StageStats st = remesh_scaffold(star.UV, star.S);
    check_structure(star.F, in, star.S);
    CHECK(st.flips_before > 0);
    CHECK(inverted_area(star.S, star.UV) <= inverted_area(in, star.UV) * (1 + 1e-12));
    const Certificate c = verify(star.S.faces, union_positions(star.UV, star.S));
    CHECK(st.flips_after == c.flipped + c.degenerate);
  }
}

TEST_CASE("remesh rejects bad options and leaves a non-finite layout alone", "[remesh]") {
  Fixture fx;
  RemeshOptions bad;
  bad.split_ratio = 0;
  CHECK_THROWS_AS(remesh_scaffold(fx.UV, fx.S, bad), InputError);
  bad = {};
  bad.growth = 0.5;
  CHECK_THROWS_AS(remesh_scaffold(fx.UV, fx.S, bad), InputError);
  // Bounds against hours of rounds or a scaffold grown past memory.
  bad = {};
  bad.iterations = std::numeric_limits<int>::max();
  CHECK_THROWS_WITH(remesh_scaffold(fx.UV, fx.S, bad), Catch::Contains("iterations must be in [0, 1000]"));
  bad = {};
  bad.max_faces_factor = 1e6;
  CHECK_THROWS_WITH(remesh_scaffold(fx.UV, fx.S, bad), Catch::Contains("max_faces_factor must be in (0, 100]"));
  CHECK_THROWS_AS(remesh_scaffold(fx.UV.topRows(n - 1), fx.S), InputError);

  fx.UV(bnd(3), 0) = std::numeric_limits<double>::quiet_NaN();
  const Scaffold in = fx.S;
  const StageStats st = remesh_scaffold(fx.UV, fx.S);
  CHECK(st.flips_before > 0);  // the triangles at the NaN corner count as flipped
  CHECK(st.flips_after == st.flips_before);
  CHECK((fx.S.faces.array() == in.faces.array()).all());
  CHECK((fx.S.points.array() == in.points.array()).all());
}
