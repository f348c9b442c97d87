// Edge-based remeshing of the scaffold's interior; the algorithm and its guarantees are in remesh.hpp.
//
// S alone is built into an OpenMesh mesh (2D positions as Vec3d with z = 0) whose vertices carry
// their union id; the four operations run on it; then it is written back in union numbering.
#include <injective_param/remesh.hpp>
#include <injective_param/verify.hpp>

#include <injective_param/errors.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace injective_param {
namespace {

struct RemeshTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;  // calc_edge_vector() returns a Normal
  // collapse() and garbage_collection() need status flags on vertices, edges and faces.
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<RemeshTraits>;
using VH = OMesh::VertexHandle;
using HH = OMesh::HalfedgeHandle;
using EH = OMesh::EdgeHandle;
using FH = OMesh::FaceHandle;
using Point = OMesh::Point;

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

CGAL::Orientation orientation(const Point& a, const Point& b, const Point& c) {
  return CGAL::orientation(Kernel::Point_2(a[0], a[1]), Kernel::Point_2(b[0], b[1]),
                           Kernel::Point_2(c[0], c[1]));
}

double signed_area(const Point& a, const Point& b, const Point& c) {
  return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

// How bad a set of triangles is. An operation must not make a fold-free neighbourhood folded,
// nor increase the inverted area of one already folded (counting folded triangles instead would
// block most moves that untangle a fold), nor add nearly degenerate triangles.
struct Damage {
  int nonpositive = 0;  // exact orientation not positive
  int degenerate = 0;   // exactly collinear, or |area| below the degeneracy threshold
  double inverted = 0;  // sum of -area over the non-positive triangles
  bool no_worse_than(const Damage& d) const {
    if (degenerate > d.degenerate) return false;
    return d.nonpositive == 0 ? nonpositive == 0 : inverted <= d.inverted;
  }
};

class Remesher {
 public:
  Remesher(const RemeshOptions& options) : o_(options) {
    m_.add_property(uid_);
    m_.add_property(locked_);
  }

  // Vertices in increasing union id, so that the mesh (and everything after) depends only on S.
  void build(const Eigen::MatrixX2d& X, const Eigen::MatrixXi& F, int n, int B) {
    const Eigen::Index N = X.rows();
    std::vector<char> used(static_cast<std::size_t>(N), 0);
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(F(f, k))] = 1;
    std::vector<VH> vh(static_cast<std::size_t>(N));
    for (Eigen::Index i = 0; i < N; ++i) {
      if (!used[static_cast<std::size_t>(i)]) continue;
      const VH v = m_.add_vertex(Point(X(i, 0), X(i, 1), 0));
      m_.property(uid_, v) = static_cast<int>(i);
      vh[static_cast<std::size_t>(i)] = v;
    }
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
      const FH fh = (a == b || b == c || a == c)
                        ? FH()
                        : m_.add_face(vh[static_cast<std::size_t>(a)], vh[static_cast<std::size_t>(b)],
                                      vh[static_cast<std::size_t>(c)]);
      if (!fh.is_valid())
        throw InputError("remesh_scaffold: scaffold face " + std::to_string(f) + " (" + std::to_string(a) +
                         ", " + std::to_string(b) + ", " + std::to_string(c) +
                         ") is degenerate or non-manifold");
    }
    // P's vertices and the box never move, even if (for a malformed S) they are not on its boundary.
    for (VH v : m_.vertices()) {
      const int id = m_.property(uid_, v);
      m_.property(locked_, v) = id < n + B || m_.is_boundary(v);
    }
    live_faces_ = initial_faces_ = static_cast<int>(m_.n_faces());
    double sum = 0;
    for (EH e : m_.edges()) sum += length(e);
    L_ = m_.n_edges() > 0 ? sum / static_cast<double>(m_.n_edges()) : 0;
    tiny_ = 1e-12 * L_ * L_;
  }

  double L() const { return L_; }
  void grow(double factor) { L_ *= factor; }
  int live_faces() const { return live_faces_; }
  int initial_faces() const { return initial_faces_; }

  // Gauss–Seidel sweep towards 1-ring barycentres, each move guarded (see remesh.hpp).
  void smooth() {
    for (int i = 0; i < static_cast<int>(m_.n_vertices()); ++i) {
      const VH v(i);
      if (m_.status(v).deleted() || locked(v)) continue;
      Point c(0, 0, 0);
      int k = 0;
      for (VH w : m_.vv_range(v)) {
        c += m_.point(w);
        ++k;
      }
      if (k == 0) continue;
      c /= k;
      const Point p = m_.point(v);
      const Damage before = ring_damage(v, p, VH());
      for (double t : {1.0, 0.5, 0.25}) {
        const Point q = t == 1.0 ? c : p + (c - p) * t;
        if (ring_damage(v, q, VH()).no_worse_than(before)) {
          m_.set_point(v, q);
          break;
        }
      }
    }
  }

  // Midpoint splits, in sweeps over the edges present at the start of each sweep. Sweeps and the
  // face cap bound the work: an interior edge next to a locked edge longer than 2·split_ratio·L
  // can never get short enough, so "split until nothing is long" need not terminate.
  void split() {
    constexpr int kMaxSweeps = 10;
    const double hi = o_.split_ratio * L_;
    const double cap = o_.max_faces_factor * initial_faces_;
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
      bool any = false;
      const int num_edges = static_cast<int>(m_.n_edges());
      for (int i = 0; i < num_edges; ++i) {
        const EH e(i);
        if (m_.status(e).deleted() || m_.is_boundary(e)) continue;
        const HH h = m_.halfedge_handle(e, 0);
        const VH a = m_.from_vertex_handle(h), b = m_.to_vertex_handle(h);
        // Pinned edges are always split: there are finitely many and splits create none.
        const bool pinned = locked(a) && locked(b);
        if (!pinned && (length(e) <= hi || live_faces_ >= cap)) continue;
        const VH mid = m_.add_vertex((m_.point(a) + m_.point(b)) * 0.5);
        m_.property(uid_, mid) = -1;
        m_.property(locked_, mid) = false;
        m_.split(e, mid);
        live_faces_ += 2;
        any = true;
      }
      if (!any) break;
    }
  }

  void collapse() {
    const double lo = o_.collapse_ratio * L_;
    for (int i = 0; i < static_cast<int>(m_.n_edges()); ++i) {
      const EH e(i);
      if (m_.status(e).deleted() || m_.is_boundary(e) || length(e) >= lo) continue;
      for (int s = 0; s < 2; ++s) {
        const HH h = m_.halfedge_handle(e, s);
        if (collapse_ok(h)) {
          m_.collapse(h);
          live_faces_ -= 2;
          break;
        }
      }
    }
    m_.garbage_collection();
  }

  void flip() {
    // Valence targets and valences, kept up to date across flips (OpenMesh's valence() circulates).
    std::vector<int> target(m_.n_vertices()), valence(m_.n_vertices());
    for (VH v : m_.vertices()) {
      target[static_cast<std::size_t>(v.idx())] = m_.is_boundary(v) ? 4 : 6;
      valence[static_cast<std::size_t>(v.idx())] = static_cast<int>(m_.valence(v));
    }
    const auto deviation = [&](VH v, int change) {
      const std::size_t i = static_cast<std::size_t>(v.idx());
      return std::abs(valence[i] + change - target[i]);
    };
    for (int i = 0; i < static_cast<int>(m_.n_edges()); ++i) {
      const EH e(i);
      if (m_.status(e).deleted() || m_.is_boundary(e)) continue;
      // Faces (b, a, c) and (a, b, d) become (a, c, d) and (c, b, d).
      const HH h0 = m_.halfedge_handle(e, 0), h1 = m_.halfedge_handle(e, 1);
      const VH a = m_.to_vertex_handle(h0), b = m_.to_vertex_handle(h1);
      const VH c = m_.to_vertex_handle(m_.next_halfedge_handle(h0));
      const VH d = m_.to_vertex_handle(m_.next_halfedge_handle(h1));
      if (locked(c) && locked(d)) continue;
      const int before = deviation(a, 0) + deviation(b, 0) + deviation(c, 0) + deviation(d, 0);
      const int after = deviation(a, -1) + deviation(b, -1) + deviation(c, 1) + deviation(d, 1);
      if (after >= before || !m_.is_flip_ok(e)) continue;
      Damage old_damage, new_damage;
      add(old_damage, b, a, c);
      add(old_damage, a, b, d);
      add(new_damage, a, c, d);
      add(new_damage, c, b, d);
      if (!new_damage.no_worse_than(old_damage)) continue;
      m_.flip(e);
      --valence[static_cast<std::size_t>(a.idx())];
      --valence[static_cast<std::size_t>(b.idx())];
      ++valence[static_cast<std::size_t>(c.idx())];
      ++valence[static_cast<std::size_t>(d.idx())];
    }
  }

  // Writes the mesh back into S: box rows kept verbatim, free vertices appended after them.
  void write(const Eigen::MatrixX2d& old_points, int n, int B, Scaffold& S) {
    m_.garbage_collection();
    std::vector<int> id(m_.n_vertices());
    int next = B;
    for (VH v : m_.vertices()) {
      const int u = m_.property(uid_, v);
      id[static_cast<std::size_t>(v.idx())] = (u >= 0 && u < n + B) ? u : n + next++;
    }
    Eigen::MatrixX2d points(next, 2);
    points.topRows(B) = old_points.topRows(B);
    for (VH v : m_.vertices()) {
      const int r = id[static_cast<std::size_t>(v.idx())] - n;
      if (r >= B) points.row(r) << m_.point(v)[0], m_.point(v)[1];
    }
    Eigen::MatrixXi faces(static_cast<Eigen::Index>(m_.n_faces()), 3);
    Eigen::Index f = 0;
    for (FH fh : m_.faces()) {
      HH h = m_.halfedge_handle(fh);
      for (int k = 0; k < 3; ++k, h = m_.next_halfedge_handle(h))
        faces(f, k) = id[static_cast<std::size_t>(m_.from_vertex_handle(h).idx())];
      ++f;
    }
    S.points = std::move(points);
    S.faces = std::move(faces);
  }

 private:
  bool locked(VH v) const { return m_.property(locked_, v); }
  double length(EH e) const { return m_.calc_edge_length(e); }

  void add(Damage& d, const Point& a, const Point& b, const Point& c) const {
    const CGAL::Orientation o = orientation(a, b, c);
    const double area = signed_area(a, b, c);
    if (o == CGAL::COLLINEAR || std::abs(area) < tiny_) ++d.degenerate;
    if (o != CGAL::POSITIVE) {
      ++d.nonpositive;
      d.inverted += std::max(0.0, -area);
    }
  }
  void add(Damage& d, VH a, VH b, VH c) const { add(d, m_.point(a), m_.point(b), m_.point(c)); }

  // Damage of the triangles around v with v placed at q, ignoring those that also contain `skip`
  // (the two triangles a collapse of v into skip deletes).
  Damage ring_damage(VH v, const Point& q, VH skip) const {
    Damage d;
    for (HH h : m_.voh_range(v)) {
      if (m_.is_boundary(h)) continue;
      const VH a = m_.to_vertex_handle(h), b = m_.to_vertex_handle(m_.next_halfedge_handle(h));
      if (a == skip || b == skip) continue;
      add(d, q, m_.point(a), m_.point(b));
    }
    return d;
  }

  // Collapse of from(h) into to(h): the checks of remesh.hpp, cheapest first.
  bool collapse_ok(HH h) {
    const VH v = m_.from_vertex_handle(h), w = m_.to_vertex_handle(h);
    if (locked(v)) return false;
    const double hi = o_.split_ratio * L_;
    const Point pw = m_.point(w);
    for (VH x : m_.vv_range(v)) {
      if (x == w) continue;
      if ((m_.point(x) - pw).norm() > hi) return false;
      if (locked(w) && locked(x) && !m_.find_halfedge(w, x).is_valid()) return false;
    }
    if (!ring_damage(v, pw, w).no_worse_than(ring_damage(v, m_.point(v), VH()))) return false;
    return m_.is_collapse_ok(h);
  }

  const RemeshOptions& o_;
  OMesh m_;
  OpenMesh::VPropHandleT<int> uid_;      // union id; -1 for vertices created by splits
  OpenMesh::VPropHandleT<bool> locked_;  // boundary of S (box or P's boundary): never moves
  double L_ = 0;
  double tiny_ = 0;
  int live_faces_ = 0;
  int initial_faces_ = 0;
};

}  // namespace

void validate_options(const RemeshOptions& options, const std::string& name) {
  const auto finite = [](double x) { return std::isfinite(x); };
  // Upper bounds keep a typo from running for hours or filling memory (a round is O(|S|) and does
  // not stop early; S may grow to max_faces_factor times its size).
  require_option(options.smoothing_passes >= 0 && options.smoothing_passes <= 1000, name + ".smoothing_passes",
                 "must be in [0, 1000]", options.smoothing_passes);
  require_option(options.iterations >= 0 && options.iterations <= 1000, name + ".iterations", "must be in [0, 1000]",
                 options.iterations);
  require_option(finite(options.split_ratio) && options.split_ratio > 0, name + ".split_ratio", "must be finite and > 0",
                 options.split_ratio);
  require_option(finite(options.collapse_ratio) && options.collapse_ratio >= 0, name + ".collapse_ratio",
                 "must be finite and >= 0", options.collapse_ratio);
  require_option(options.max_faces_factor > 0 && options.max_faces_factor <= 100, name + ".max_faces_factor",
                 "must be in (0, 100]", options.max_faces_factor);
  require_option(finite(options.growth) && options.growth >= 1, name + ".growth", "must be finite and >= 1",
                 options.growth);
  require_option(options.iteration_smoothing_passes >= 0 && options.iteration_smoothing_passes <= 1000,
                 name + ".iteration_smoothing_passes", "must be in [0, 1000]", options.iteration_smoothing_passes);
}

StageStats remesh_scaffold(const Eigen::MatrixX2d& UV, Scaffold& S, const RemeshOptions& options,
                           const StageControl& control) {
  const auto start = StageControl::Clock::now();
  StageStats stats;
  stats.stage = "remesh";

  const int n = S.num_mesh_vertices;
  const int B = static_cast<int>(S.box_vertices.size());
  if (n < 0 || UV.rows() != n)
    throw InputError("remesh_scaffold: UV has " + std::to_string(UV.rows()) + " rows, scaffold expects " +
                     std::to_string(n));
  validate_options(options, "remesh_scaffold: RemeshOptions");
  if (S.faces.size() > 0 && S.faces.cols() != 3) throw InputError("remesh_scaffold: S.faces is not m×3");
  const Eigen::Index N = n + S.points.rows();
  for (Eigen::Index f = 0; f < S.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (S.faces(f, k) < 0 || S.faces(f, k) >= N)
        throw InputError("remesh_scaffold: scaffold face " + std::to_string(f) + " has vertex " +
                         std::to_string(S.faces(f, k)) + " out of range [0, " + std::to_string(N) + ")");
  if (B > S.points.rows()) throw InputError("remesh_scaffold: more box vertices than scaffold points");
  std::vector<char> is_box(static_cast<std::size_t>(B), 0);
  for (int id : S.box_vertices) {
    if (id < n || id >= n + B || is_box[static_cast<std::size_t>(id - n)])
      throw InputError("remesh_scaffold: box vertices must be S.points rows 0..B-1 (got union id " +
                       std::to_string(id) + ")");
    is_box[static_cast<std::size_t>(id - n)] = 1;
  }

  Eigen::MatrixX2d X(N, 2);
  X.topRows(n) = UV.topRows(n);
  X.bottomRows(S.points.rows()) = S.points;
  stats.flips_before = stats.flips_after = count_nonpositive_triangles(S.faces, X);
  if (control.expired() || !X.allFinite()) {  // a non-finite layout: nothing to aim for, leave S as is
    stats.stopped_by_time = control.expired();
    stats.seconds = seconds_since(start);
    return stats;
  }

  Remesher r(options);
  r.build(X, S.faces, n, B);
  if (!(r.L() > 0) || !std::isfinite(r.L())) {  // nothing sensible to aim for: leave S as it is
    stats.seconds = seconds_since(start);
    return stats;
  }

  for (int p = 0; p < options.smoothing_passes; ++p) {
    if (control.expired()) {
      stats.stopped_by_time = true;
      break;
    }
    r.smooth();
  }
  for (int it = 0; it < options.iterations && !stats.stopped_by_time; ++it) {
    if (control.expired()) {
      stats.stopped_by_time = true;
      break;
    }
    if (r.live_faces() >= options.max_faces_factor * r.initial_faces()) r.grow(options.growth);
    r.split();
    r.collapse();
    r.flip();
    for (int p = 0; p < options.iteration_smoothing_passes; ++p) r.smooth();
    stats.history.push_back(r.live_faces());
    stats.iterations = it + 1;
    control.report("remesh", static_cast<double>(it + 1) / options.iterations);
  }

  const Eigen::MatrixX2d old_points = S.points;
  r.write(old_points, n, B, S);
  Eigen::MatrixX2d Y(n + S.points.rows(), 2);
  Y.topRows(n) = UV.topRows(n);
  Y.bottomRows(S.points.rows()) = S.points;
  stats.flips_after = count_nonpositive_triangles(S.faces, Y);
  stats.seconds = seconds_since(start);
  return stats;
}

}  // namespace injective_param
