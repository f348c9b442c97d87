// Exact certificate of global injectivity; the argument is in verify.hpp.
//
// CGAL stays in this translation unit so that users of the public headers never compile it.
#include <injective_param/verify.hpp>

#include <injective_param/sd_optimizer.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Intersections_2/Segment_2_Segment_2.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace injective_param {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_2;
using Segment = Kernel::Segment_2;

constexpr std::ptrdiff_t kBoxCutoff = 10;  // CGAL's default: below it, pairs are tested directly

// A box whose id is our own index, so that ids follow our deterministic edge order rather than
// a process-wide counter (Box_d's ID_EXPLICIT policy).
struct IndexedBox {
  using NT = double;
  using ID = std::size_t;
  double lo[2];
  double hi[2];
  std::size_t index;
  static int dimension() { return 2; }
  double min_coord(int d) const { return lo[d]; }
  double max_coord(int d) const { return hi[d]; }
  std::size_t id() const { return index; }
};

// Bounding boxes of double points are exact (min and max of doubles), so no candidate pair is
// lost to rounding as long as the boxes are compared as closed sets.
IndexedBox box_around(std::size_t index, std::initializer_list<Point> points) {
  const Point& first = *points.begin();
  IndexedBox box{{first.x(), first.y()}, {first.x(), first.y()}, index};
  for (const Point& p : points) {
    box.lo[0] = std::min(box.lo[0], p.x());
    box.lo[1] = std::min(box.lo[1], p.y());
    box.hi[0] = std::max(box.hi[0], p.x());
    box.hi[1] = std::max(box.hi[1], p.y());
  }
  return box;
}

struct DirectedEdge {
  int from;
  int to;
};

// The validated input with exact points. Non-finite UVs get a placeholder point and are never
// handed to a predicate: CGAL's exact fallback cannot represent them.
struct Layout {
  const Eigen::MatrixXi& F;
  std::vector<Point> points;
  std::vector<char> finite;
  std::vector<char> referenced;
};

std::string face_error(Eigen::Index f, const std::string& what) {
  return "verify: face " + std::to_string(f) + " " + what;
}

void validate_faces(const Eigen::MatrixXi& F, Eigen::Index num_vertices) {
  if (F.rows() > 0 && F.cols() != 3)
    throw InputError("verify: F must have 3 columns, got " + std::to_string(F.cols()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int v = F(f, c);
      if (v < 0 || v >= num_vertices)
        throw InputError(face_error(f, "refers to vertex " + std::to_string(v) + ", but UV has " +
                                           std::to_string(num_vertices) + " rows"));
    }
    if (F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 2) == F(f, 0))
      throw InputError(face_error(f, "repeats a vertex (" + std::to_string(F(f, 0)) + ", " +
                                         std::to_string(F(f, 1)) + ", " + std::to_string(F(f, 2)) +
                                         ")"));
  }
}

void validate_constraints(const ConstraintMap& constraints, Eigen::Index num_vertices) {
  for (const auto& [index, target] : constraints) {
    if (index < 0 || index >= num_vertices)
      throw InputError("verify: constraint on vertex " + std::to_string(index) + ", but UV has " +
                       std::to_string(num_vertices) + " rows");
    if (!target.allFinite())
      throw InputError("verify: constraint on vertex " + std::to_string(index) +
                       " has a non-finite target");
  }
}

Layout make_layout(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV) {
  Layout layout{F, {}, {}, {}};
  const Eigen::Index n = UV.rows();
  layout.points.reserve(static_cast<std::size_t>(n));
  layout.finite.resize(static_cast<std::size_t>(n));
  layout.referenced.assign(static_cast<std::size_t>(n), 0);
  for (Eigen::Index v = 0; v < n; ++v) {
    const bool finite = std::isfinite(UV(v, 0)) && std::isfinite(UV(v, 1));
    layout.finite[v] = finite;
    layout.points.emplace_back(finite ? UV(v, 0) : 0.0, finite ? UV(v, 1) : 0.0);
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) layout.referenced[F(f, c)] = 1;
  return layout;
}

void count_non_finite(const Layout& layout, Certificate& cert) {
  for (std::size_t v = 0; v < layout.finite.size(); ++v)
    if (layout.referenced[v] && !layout.finite[v]) ++cert.non_finite_vertices;
}

// `bad`, when given, receives the flipped and degenerate faces in order.
void check_orientations(const Layout& layout, Certificate& cert, std::vector<int>* bad = nullptr) {
  const Eigen::MatrixXi& F = layout.F;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    CGAL::Orientation orientation = CGAL::COLLINEAR;  // a face we cannot orient is not certified
    if (layout.finite[a] && layout.finite[b] && layout.finite[c])
      orientation = CGAL::orientation(layout.points[a], layout.points[b], layout.points[c]);
    if (orientation == CGAL::LEFT_TURN) continue;
    ++(orientation == CGAL::RIGHT_TURN ? cert.flipped : cert.degenerate);
    if (cert.first_bad_face < 0) cert.first_bad_face = static_cast<int>(f);
    if (bad) bad->push_back(static_cast<int>(f));
  }
}

// Sorting the half-edges by undirected key groups the faces of each edge: O(m log m), and any
// triangle soup works (no halfedge structure, no disk assumption). Returns the boundary edges in
// key order, which depends only on the set of faces, not on the order of F's rows.
std::vector<DirectedEdge> classify_edges(const Eigen::MatrixXi& F, Certificate& cert) {
  struct HalfEdge {
    std::uint64_t key;
    int from;
    int to;
  };
  std::vector<HalfEdge> half;
  half.reserve(static_cast<std::size_t>(3 * F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int from = F(f, c), to = F(f, (c + 1) % 3);
      const auto lo = static_cast<std::uint64_t>(std::min(from, to));
      const auto hi = static_cast<std::uint64_t>(std::max(from, to));
      half.push_back({(lo << 32) | hi, from, to});
    }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.from < y.from;
  });

  std::vector<DirectedEdge> boundary;
  for (std::size_t i = 0, j = 0; i < half.size(); i = j) {
    while (j < half.size() && half[j].key == half[i].key) ++j;
    if (j - i == 1) {
      boundary.push_back({half[i].from, half[i].to});
    } else if (j - i > 2 || half[i].from == half[i + 1].from) {
      // Positive triangles on the same side of an edge overlap, so this is never injective.
      ++cert.nonmanifold_edges;
    }
  }
  cert.boundary_edges = static_cast<int>(boundary.size());
  return boundary;
}

// Boundary loops as vertex cycles in face orientation. Empty when some boundary vertex has not
// exactly one incoming and one outgoing boundary edge: the loops are then ambiguous, and the
// "consecutive edges may touch" rule would let two fans sharing a vertex overlap unnoticed.
std::vector<std::vector<int>> trace_boundary_loops(const std::vector<DirectedEdge>& edges,
                                                   std::size_t num_vertices, Certificate& cert) {
  std::vector<int> out_degree(num_vertices, 0), in_degree(num_vertices, 0), next(num_vertices, -1);
  for (const DirectedEdge& e : edges) {
    ++out_degree[e.from];
    ++in_degree[e.to];
    next[e.from] = e.to;
  }
  for (std::size_t v = 0; v < num_vertices; ++v)
    if ((out_degree[v] || in_degree[v]) && (out_degree[v] != 1 || in_degree[v] != 1))
      ++cert.nonmanifold_vertices;
  if (cert.nonmanifold_vertices > 0) return {};

  std::vector<std::vector<int>> loops;
  std::vector<char> visited(num_vertices, 0);
  for (const DirectedEdge& e : edges) {
    if (visited[e.from]) continue;
    std::vector<int> loop;
    for (int v = e.from; !visited[v]; v = next[v]) {
      visited[v] = 1;
      loop.push_back(v);
    }
    loops.push_back(std::move(loop));
  }
  cert.boundary_loops = static_cast<int>(loops.size());
  return loops;
}

// Two boundary edges may only meet at a vertex they share.
bool meet_illegally(const DirectedEdge& e, const DirectedEdge& g, const std::vector<Point>& p) {
  int shared = -1, u = -1, w = -1;
  if (e.from == g.from || e.from == g.to) {
    shared = e.from;
    u = e.to;
    w = e.from == g.from ? g.to : g.from;
  } else if (e.to == g.from || e.to == g.to) {
    shared = e.to;
    u = e.from;
    w = e.to == g.from ? g.to : g.from;
  }
  if (shared < 0) return CGAL::do_intersect(Segment(p[e.from], p[e.to]), Segment(p[g.from], p[g.to]));
  // Two segments leaving a common point meet again only if they run along a common ray, i.e.
  // the common point does not separate their other endpoints.
  return CGAL::orientation(p[shared], p[u], p[w]) == CGAL::COLLINEAR &&
         !CGAL::collinear_are_ordered_along_line(p[u], p[shared], p[w]);
}

void check_boundary_simplicity(const std::vector<DirectedEdge>& edges, const Layout& layout,
                               Certificate& cert) {
  const std::vector<Point>& p = layout.points;
  std::vector<IndexedBox> boxes;
  boxes.reserve(edges.size());
  bool all_finite = true;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (layout.finite[edges[i].from] && layout.finite[edges[i].to])
      boxes.push_back(box_around(i, {p[edges[i].from], p[edges[i].to]}));
    else
      all_finite = false;
  }

  // The callback order is an implementation detail of the segment tree: keep the smallest pair.
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::pair<std::size_t, std::size_t> first{kNone, kNone};
  auto test_pair = [&](const IndexedBox& a, const IndexedBox& b) {
    if (!meet_illegally(edges[a.index], edges[b.index], p)) return;
    ++cert.boundary_intersections;
    first = std::min(first, std::make_pair(std::min(a.index, b.index), std::max(a.index, b.index)));
  };
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), test_pair, kBoxCutoff,
                                CGAL::Box_intersection_d::CLOSED);

  if (cert.boundary_intersections > 0) {
    cert.first_intersection[0] = edges[first.first].from;
    cert.first_intersection[1] = edges[first.first].to;
    cert.first_intersection[2] = edges[first.second].from;
    cert.first_intersection[3] = edges[first.second].to;
  }
  cert.simple_boundary = all_finite && cert.boundary_intersections == 0;
}

// Whether the directed line a->b has q = v + (-e, -e^2) on its left, for an infinitesimal e > 0.
// orient(a, b, q) = orient(a, b, v) + e (b.y - a.y) - e^2 (b.x - a.x): the first nonzero term
// decides, and for a != b one always is, so q lies on no line through two vertices.
bool perturbed_left_of(const Point& a, const Point& b, const Point& v) {
  const CGAL::Orientation o = CGAL::orientation(a, b, v);
  if (o != CGAL::COLLINEAR) return o == CGAL::LEFT_TURN;
  if (b.y() != a.y()) return b.y() > a.y();
  return b.x() < a.x();
}

// A loop's lexicographically smallest vertex is convex, so the turn there gives the loop's
// orientation exactly; the region just left of it is outside the loop.
std::size_t lowest_corner(const std::vector<int>& loop, const std::vector<Point>& p) {
  std::size_t best = 0;
  for (std::size_t k = 1; k < loop.size(); ++k)
    if (CGAL::compare_xy(p[loop[k]], p[loop[best]]) == CGAL::SMALLER) best = k;
  return best;
}

std::vector<int> ccw_loop_probes(const std::vector<std::vector<int>>& loops, const std::vector<Point>& p) {
  std::vector<int> probes;
  for (const std::vector<int>& loop : loops) {
    const std::size_t k = lowest_corner(loop, p);
    const int prev = loop[(k + loop.size() - 1) % loop.size()], next = loop[(k + 1) % loop.size()];
    if (CGAL::orientation(p[prev], p[loop[k]], p[next]) == CGAL::LEFT_TURN) probes.push_back(loop[k]);
  }
  return probes;
}

// With positive triangles, the number of triangles covering a point is the boundary's winding
// number around it; disjoint simple loops keep it <= 1 iff the point just outside every CCW loop
// is covered by no triangle. Only called when every face is positive and the boundary simple.
void check_loop_nesting(const std::vector<std::vector<int>>& loops, const Layout& layout,
                        Certificate& cert) {
  if (loops.size() < 2) return;  // one simple loop winds at most once
  const std::vector<Point>& p = layout.points;
  const std::vector<int> probes = ccw_loop_probes(loops, p);
  if (probes.empty()) return;

  const Eigen::MatrixXi& F = layout.F;
  const auto num_faces = static_cast<std::size_t>(F.rows());
  std::vector<IndexedBox> triangles, points;
  triangles.reserve(num_faces);
  for (std::size_t f = 0; f < num_faces; ++f)
    triangles.push_back(box_around(f, {p[F(f, 0)], p[F(f, 1)], p[F(f, 2)]}));
  for (std::size_t k = 0; k < probes.size(); ++k) points.push_back(box_around(num_faces + k, {p[probes[k]]}));

  std::vector<int> covered(probes.size(), 0);
  auto test_pair = [&](const IndexedBox& a, const IndexedBox& b) {
    const IndexedBox& tri = a.index < num_faces ? a : b;
    const IndexedBox& probe = a.index < num_faces ? b : a;
    const std::size_t f = tri.index, k = probe.index - num_faces;
    const Point &pa = p[F(f, 0)], &pb = p[F(f, 1)], &pc = p[F(f, 2)], &v = p[probes[k]];
    if (perturbed_left_of(pa, pb, v) && perturbed_left_of(pb, pc, v) && perturbed_left_of(pc, pa, v))
      ++covered[k];
  };
  CGAL::box_intersection_d(triangles.begin(), triangles.end(), points.begin(), points.end(), test_pair,
                           kBoxCutoff, CGAL::Box_intersection_d::CLOSED,
                           CGAL::Box_intersection_d::BIPARTITE);
  cert.nested_loops = static_cast<int>(std::count_if(covered.begin(), covered.end(), [](int c) { return c > 0; }));
}

bool locally_certified(const Certificate& cert) {
  return cert.num_faces > 0 && cert.flipped == 0 && cert.degenerate == 0 &&
         cert.non_finite_vertices == 0 && cert.nonmanifold_edges == 0 &&
         cert.nonmanifold_vertices == 0 && cert.simple_boundary;
}

// Everything but constraints and energy. F must have been validated against UV.
Certificate certify_layout(const Layout& layout) {
  Certificate cert;
  cert.num_faces = static_cast<int>(layout.F.rows());
  count_non_finite(layout, cert);
  check_orientations(layout, cert);
  const std::vector<DirectedEdge> boundary = classify_edges(layout.F, cert);
  const std::vector<std::vector<int>> loops = trace_boundary_loops(boundary, layout.points.size(), cert);
  check_boundary_simplicity(boundary, layout, cert);
  if (locally_certified(cert)) check_loop_nesting(loops, layout, cert);
  cert.injective = locally_certified(cert) && cert.nested_loops == 0;
  return cert;
}

// Diagonal of the bounding box of the finite UVs that F uses, 1 if that box is a point.
double layout_diagonal(const Layout& layout) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf};
  for (std::size_t v = 0; v < layout.points.size(); ++v) {
    if (!layout.referenced[v] || !layout.finite[v]) continue;
    const double xy[2] = {layout.points[v].x(), layout.points[v].y()};
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], xy[d]);
      hi[d] = std::max(hi[d], xy[d]);
    }
  }
  const double diagonal = lo[0] <= hi[0] ? std::hypot(hi[0] - lo[0], hi[1] - lo[1]) : 0.0;
  return diagonal > 0 ? diagonal : 1.0;
}

// A NaN residual (non-finite UV) must win over every number, including +inf.
bool worse_residual(double r, double current) {
  if (std::isnan(current)) return false;
  return std::isnan(r) || r > current;
}

void check_constraints(const Eigen::MatrixX2d& UV, const ConstraintMap& constraints,
                       const VerifyOptions& options, const Layout& layout, Certificate& cert) {
  cert.num_constraints = static_cast<int>(constraints.size());
  for (const auto& [index, target] : constraints) {
    // hypot: a squared distance would overflow for targets beyond 1e154 (reported as inf).
    const double r = std::hypot(UV(index, 0) - target.x(), UV(index, 1) - target.y());
    if (cert.worst_constraint < 0 || worse_residual(r, cert.max_constraint_residual)) {
      cert.max_constraint_residual = r;
      cert.worst_constraint = index;
    }
  }
  cert.max_relative_constraint_residual = cert.max_constraint_residual / layout_diagonal(layout);
  cert.constraints_satisfied = cert.max_relative_constraint_residual <= options.constraint_tolerance;
}

std::string format_number(double x, const char* format) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, x);
  return buffer;
}

std::string plural(int count, const std::string& noun) {
  return std::to_string(count) + " " + noun + (count == 1 ? "" : "s");
}

class JsonWriter {
 public:
  JsonWriter& add(const char* key, int value) { return raw(key, std::to_string(value)); }
  JsonWriter& add(const char* key, bool value) { return raw(key, value ? "true" : "false"); }
  JsonWriter& add(const char* key, double value) {
    return raw(key, std::isfinite(value) ? format_number(value, "%.17g") : "null");
  }
  JsonWriter& add(const char* key, const int (&values)[4]) {
    std::string array = "[";
    for (int i = 0; i < 4; ++i) array += (i ? ", " : "") + std::to_string(values[i]);
    return raw(key, array + "]");
  }
  std::string str() const { return text_ + "}"; }

 private:
  JsonWriter& raw(const char* key, const std::string& value) {
    text_ += (text_.size() > 1 ? ", \"" : "\"") + std::string(key) + "\": " + value;
    return *this;
  }
  std::string text_ = "{";
};

}  // namespace

Certificate verify(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV,
                   const ConstraintMap& constraints, const VerifyOptions& options) {
  if (V.rows() != UV.rows())
    throw InputError("verify: V has " + std::to_string(V.rows()) + " rows but UV has " +
                     std::to_string(UV.rows()));
  if (V.cols() != 3) throw InputError("verify: V must have 3 columns, got " + std::to_string(V.cols()));
  for (Eigen::Index v = 0; v < V.rows(); ++v)  // the energy's rest shapes
    if (!V.row(v).allFinite()) throw InputError("verify: vertex " + std::to_string(v) + " of V is not finite");
  require_option(options.constraint_tolerance >= 0 && std::isfinite(options.constraint_tolerance),
                 "VerifyOptions::constraint_tolerance", "must be finite and >= 0", options.constraint_tolerance);
  validate_faces(F, UV.rows());
  validate_constraints(constraints, UV.rows());
  const Layout layout = make_layout(F, UV);
  Certificate cert = certify_layout(layout);
  check_constraints(UV, constraints, options, layout, cert);
  cert.sd_energy = symmetric_dirichlet(V, F, UV);
  // From a finite UV (V is, checked above), NaN comes only from overflow (inf - inf in the
  // Jacobian of a layout near 1e300): the energy, at least 4, is then beyond double, as with a
  // degenerate face.
  if (std::isnan(cert.sd_energy) && cert.non_finite_vertices == 0)
    cert.sd_energy = std::numeric_limits<double>::infinity();
  cert.has_energy = true;
  return cert;
}

Certificate verify(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV) {
  validate_faces(F, UV.rows());
  Certificate cert = certify_layout(make_layout(F, UV));
  cert.sd_energy = std::numeric_limits<double>::quiet_NaN();
  cert.has_energy = false;
  return cert;
}

std::vector<int> nonpositive_triangles(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X) {
  validate_faces(F, X.rows());
  Certificate cert;
  std::vector<int> bad;
  check_orientations(make_layout(F, X), cert, &bad);
  return bad;
}

int count_nonpositive_triangles(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X) {
  return static_cast<int>(nonpositive_triangles(F, X).size());
}

std::string Certificate::summary() const {
  std::ostringstream s;
  s << (injective ? "injective; " : "NOT injective: ");
  if (num_faces == 0) s << "no faces, ";
  s << flipped << " flipped, " << degenerate << " degenerate";
  if (first_bad_face >= 0) s << " (first: face " << first_bad_face << ")";
  s << ", " << plural(boundary_intersections, "boundary intersection");
  if (boundary_intersections > 0)
    s << " (first: edges " << first_intersection[0] << "-" << first_intersection[1] << " and "
      << first_intersection[2] << "-" << first_intersection[3] << ")";
  if (non_finite_vertices > 0) s << ", " << plural(non_finite_vertices, "non-finite vertex UV");
  if (nonmanifold_edges > 0) s << ", " << plural(nonmanifold_edges, "non-manifold edge");
  if (nonmanifold_vertices > 0) s << ", " << plural(nonmanifold_vertices, "non-manifold boundary vertex");
  if (nested_loops > 0) s << ", " << plural(nested_loops, "boundary loop") << " inside other triangles";
  if (num_constraints == 0) {
    s << "; no constraints";
  } else {
    s << "; max constraint residual " << format_number(max_constraint_residual, "%.6g") << " at vertex "
      << worst_constraint << " (relative " << format_number(max_relative_constraint_residual, "%.6g")
      << (constraints_satisfied ? ")" : ", over tolerance)");
  }
  if (has_energy) s << "; SD energy " << format_number(sd_energy, "%.6g");
  return s.str();
}

std::string to_json(const Certificate& c) {
  JsonWriter json;
  json.add("num_faces", c.num_faces)
      .add("flipped", c.flipped)
      .add("degenerate", c.degenerate)
      .add("first_bad_face", c.first_bad_face)
      .add("non_finite_vertices", c.non_finite_vertices)
      .add("boundary_edges", c.boundary_edges)
      .add("nonmanifold_edges", c.nonmanifold_edges)
      .add("nonmanifold_vertices", c.nonmanifold_vertices)
      .add("boundary_loops", c.boundary_loops)
      .add("boundary_intersections", c.boundary_intersections)
      .add("first_intersection", c.first_intersection)
      .add("simple_boundary", c.simple_boundary)
      .add("nested_loops", c.nested_loops)
      .add("injective", c.injective)
      .add("num_constraints", c.num_constraints)
      .add("max_constraint_residual", c.max_constraint_residual)
      .add("worst_constraint", c.worst_constraint)
      .add("max_relative_constraint_residual", c.max_relative_constraint_residual)
      .add("constraints_satisfied", c.constraints_satisfied)
      .add("sd_energy", c.sd_energy)
      .add("has_energy", c.has_energy)
      .add("success", c.success());
  return json.str();
}

}  // namespace injective_param
