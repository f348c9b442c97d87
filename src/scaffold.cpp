// Scaffold construction: CGAL constrained Delaunay triangulation between P's boundary and a box.
//
// Steps: validate -> box -> CDT of box samples + boundary loop (both as closed constraint
// polygons) -> nesting-level flood fill (0 outside the box, 1 scaffold, 2 inside P) -> optional
// area refinement by interior points only -> check that the constraints are exactly the input
// edges -> export the level-1 faces in union numbering.
#include <injective_param/errors.hpp>
#include <injective_param/scaffold.hpp>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Spatial_sort_traits_adapter_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <numeric>
#include <stdexcept>
#include <string>

namespace injective_param {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_2;

// A scaffold need not dwarf the mesh: the area bound asks for no more triangles of the largest
// size than this or 4n. The benchmark's step-3 scaffolds have at most 2n points
// (camel-patch2.fold.2: 15954, n = 8019), all below it.
constexpr double kLargestTriangleCount = 20000;

struct FaceInfo {
  int level = -1;  // nesting level: 0 outside the box, 1 scaffold region, 2 inside P; -1 unknown
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;  // info = union id
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// No_constraint_intersection_tag: crossing constraints throw instead of being split, which is
// exactly the "boundary is not simple" test we need.
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::No_constraint_intersection_tag>;
using VertexHandle = CDT::Vertex_handle;
using FaceHandle = CDT::Face_handle;

constexpr int kScaffoldLevel = 1;
// A box side is never shorter than this fraction of the longer one, so that a thin layout (or a
// set of points on a line) still gets a box of positive area with room on every side.
constexpr double kMinRelativeExtent = 0.05;

struct Box {
  double lo[2], hi[2];
};

}  // namespace

void validate_options(const ScaffoldOptions& options, const std::string& name) {
  // Bounds far beyond any useful value, short of what breaks: a box a hair larger than the layout
  // leaves no margin to rounding, one 1e300 times it has an infinite area, and 2^30 samples a side
  // overflow the point count. 10000 samples a side (the paper's 15 is plenty) keep the first
  // factorization of P ∪ S, which no deadline interrupts, short: with 100000, a 10×10 grid's
  // flip removal spent 6.8 s before its first iteration, under a 2 s time limit.
  require_option(options.box_scale >= 1.001 && options.box_scale <= 1e6, name + ".box_scale",
                 "must be in [1.001, 1e6]", options.box_scale);
  require_option(options.samples_per_side >= 2 && options.samples_per_side <= 10000, name + ".samples_per_side",
                 "must be in [2, 10000]", options.samples_per_side);
  require_option(options.rho > 0.0, name + ".rho", "must be > 0 (infinity = no refinement)", options.rho);
}

namespace {

std::string edge_name(int a, int b) { return std::to_string(a) + "-" + std::to_string(b); }

void validate(const Eigen::MatrixX2d& UV, const std::vector<int>& loop, const std::vector<Eigen::Vector2d>& contain,
              const ScaffoldOptions& options) {
  validate_options(options, "scaffold: ScaffoldOptions");
  if (loop.size() < 3)
    throw InputError("scaffold: boundary loop needs at least 3 vertices, got " + std::to_string(loop.size()));
  for (int v : loop) {
    if (v < 0 || v >= UV.rows())
      throw InputError("scaffold: boundary vertex " + std::to_string(v) + " out of range of UV (" +
                       std::to_string(UV.rows()) + " rows)");
    if (!std::isfinite(UV(v, 0)) || !std::isfinite(UV(v, 1)))
      throw InputError("scaffold: boundary vertex " + std::to_string(v) + " has a non-finite UV");
  }
  for (size_t k = 0; k < contain.size(); ++k)
    if (!contain[k].allFinite())
      throw InputError("scaffold: point " + std::to_string(k) + " to contain is not finite");
}

Box scaffold_box(const Eigen::MatrixX2d& UV, const std::vector<int>& loop, const std::vector<Eigen::Vector2d>& contain,
                 double scale) {
  Box bb{{UV(loop[0], 0), UV(loop[0], 1)}, {UV(loop[0], 0), UV(loop[0], 1)}};
  auto grow = [&](double x, double y) {
    bb.lo[0] = std::min(bb.lo[0], x), bb.hi[0] = std::max(bb.hi[0], x);
    bb.lo[1] = std::min(bb.lo[1], y), bb.hi[1] = std::max(bb.hi[1], y);
  };
  for (int v : loop) grow(UV(v, 0), UV(v, 1));
  for (const Eigen::Vector2d& p : contain) grow(p.x(), p.y());

  double extent[2] = {bb.hi[0] - bb.lo[0], bb.hi[1] - bb.lo[1]};
  double largest = std::max(extent[0], extent[1]);
  if (largest == 0) largest = std::max(1.0, std::abs(bb.lo[0]) + std::abs(bb.lo[1]));
  Box box;
  for (int d = 0; d < 2; ++d) {
    const double half = 0.5 * scale * std::max(extent[d], kMinRelativeExtent * largest);
    const double centre = 0.5 * (bb.lo[d] + bb.hi[d]);
    box.lo[d] = centre - half;
    box.hi[d] = centre + half;
    // A scale within rounding of 1 could leave a point on the box: the union would not be a
    // triangulation of the box any more.
    if (!(box.lo[d] < bb.lo[d] && bb.hi[d] < box.hi[d]))
      throw InputError("scaffold: box_scale " + std::to_string(scale) + " leaves no margin around the layout");
  }
  return box;
}

// samples_per_side points per side, corners included, CCW from the lower-left corner. Points of a
// side share their fixed coordinate exactly, so every side is straight.
std::vector<Point> box_samples(const Box& box, int samples_per_side) {
  const int m = samples_per_side - 1;
  auto lerp = [m](double a, double b, int j) { return a + (b - a) * (static_cast<double>(j) / m); };
  std::vector<Point> points;
  points.reserve(4 * m);
  for (int j = 0; j < m; ++j) points.emplace_back(lerp(box.lo[0], box.hi[0], j), box.lo[1]);
  for (int j = 0; j < m; ++j) points.emplace_back(box.hi[0], lerp(box.lo[1], box.hi[1], j));
  for (int j = 0; j < m; ++j) points.emplace_back(lerp(box.hi[0], box.lo[0], j), box.hi[1]);
  for (int j = 0; j < m; ++j) points.emplace_back(box.lo[0], lerp(box.hi[1], box.lo[1], j));
  return points;
}

// Inserts points[k] with union id ids[k] in spatial order (fast hinted insertion); returns the
// vertex handle of each point. Two points at one position are an input error.
std::vector<VertexHandle> insert_points(CDT& cdt, const std::vector<Point>& points, const std::vector<int>& ids) {
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  using Traits = CGAL::Spatial_sort_traits_adapter_2<K, CGAL::Pointer_property_map<Point>::const_type>;
  CGAL::spatial_sort(order.begin(), order.end(), Traits(CGAL::make_property_map(points)));

  std::vector<VertexHandle> handles(points.size());
  FaceHandle hint;
  for (std::size_t k : order) {
    const std::size_t before = cdt.number_of_vertices();
    VertexHandle v = cdt.insert(points[k], hint);
    if (cdt.number_of_vertices() == before) {
      if (v->info() == ids[k])
        throw InputError("layout boundary is not simple: vertex " + std::to_string(ids[k]) +
                         " appears twice in the boundary loop");
      throw InputError("layout boundary is not simple: boundary vertices " + std::to_string(v->info()) + " and " +
                       std::to_string(ids[k]) + " have the same position");
    }
    v->info() = ids[k];
    handles[k] = v;
    hint = v->face();
  }
  return handles;
}

bool is_constrained_edge(const CDT& cdt, VertexHandle a, VertexHandle b) {
  FaceHandle f;
  int i;
  return cdt.is_edge(a, b, f, i) && f->is_constrained(i);
}

// Flood fill across the triangulation; crossing a constrained edge increases the level by one.
void mark_nesting_levels(CDT& cdt) {
  std::vector<FaceHandle> seeds{cdt.infinite_face()}, next, stack;
  for (int level = 0; !seeds.empty(); ++level) {
    next.clear();
    for (FaceHandle s : seeds) {
      if (s->info().level != -1) continue;
      s->info().level = level;
      stack.push_back(s);
      while (!stack.empty()) {
        const FaceHandle f = stack.back();
        stack.pop_back();
        for (int i = 0; i < 3; ++i) {
          const FaceHandle g = f->neighbor(i);
          if (g->info().level != -1) continue;
          if (f->is_constrained(i)) {
            next.push_back(g);
          } else {
            g->info().level = level;
            stack.push_back(g);
          }
        }
      }
    }
    seeds.swap(next);
  }
}

double face_area(FaceHandle f) {
  const Point &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
  return 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
}

// A scaffold face waiting for refinement, identified by its vertices: CGAL recycles face
// handles, vertices are never removed.
using LargeFace = std::array<VertexHandle, 3>;

LargeFace large_face(FaceHandle f) { return {f->vertex(0), f->vertex(1), f->vertex(2)}; }

// Where to refine face f: its circumcenter when that lies strictly inside a scaffold face, f is in
// its conflict zone (so f is destroyed) and it encroaches no constrained edge (it would make
// slivers against the fixed boundary); otherwise the centroid. Returns false when neither works
// (a needle too thin for its centroid to round into it): that face is left as it is.
bool refinement_point(const CDT& cdt, FaceHandle f, Point& point, FaceHandle& location,
                      std::vector<FaceHandle>& conflicts, std::vector<CDT::Edge>& zone_boundary) {
  const Point &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
  CDT::Locate_type type;
  int li;
  const Point centre = CGAL::circumcenter(a, b, c);
  if (std::isfinite(centre.x()) && std::isfinite(centre.y())) {
    location = cdt.locate(centre, type, li, f);
    if (type == CDT::FACE && location->info().level == kScaffoldLevel) {
      conflicts.clear();
      zone_boundary.clear();
      cdt.get_conflicts_and_boundary(centre, std::back_inserter(conflicts), std::back_inserter(zone_boundary),
                                     location);
      bool ok = std::find(conflicts.begin(), conflicts.end(), f) != conflicts.end();
      for (const CDT::Edge& e : zone_boundary) {
        if (!ok) break;
        if (!e.first->is_constrained(e.second)) continue;
        const Point& p = e.first->vertex(CDT::cw(e.second))->point();
        const Point& q = e.first->vertex(CDT::ccw(e.second))->point();
        ok = (p - centre) * (q - centre) > 0;  // outside the diametral circle of pq
      }
      if (ok) {
        point = centre;
        return true;
      }
    }
  }
  // The centroid must land in f itself (it may not after rounding, for a needle): otherwise f
  // would survive the insertion without being queued again.
  point = CGAL::centroid(a, b, c);
  location = cdt.locate(point, type, li, f);
  return type == CDT::FACE && location == f;
}

// Inserts interior points until every scaffold face has area <= max_area. First-in first-out:
// faces created by an insertion are refined soon after and near it, which keeps the walks short
// and the memory access local (a largest-first heap was 4x slower at 70k points, same quality).
// New points get union ids first_id, first_id + 1, ... and are appended to `added`.
void refine(CDT& cdt, double max_area, int first_id, double region_area, std::vector<Point>& added) {
  std::deque<LargeFace> queue;
  for (FaceHandle f : cdt.finite_face_handles())
    if (f->info().level == kScaffoldLevel && face_area(f) > max_area) queue.push_back(large_face(f));
  // Each insertion destroys a face larger than max_area; this bound is only reached by a bug.
  const double limit = 16.0 * region_area / max_area + 16.0 * static_cast<double>(cdt.number_of_vertices()) + 1000;
  std::vector<FaceHandle> conflicts;
  std::vector<CDT::Edge> zone_boundary;
  while (!queue.empty()) {
    const LargeFace face = queue.front();
    queue.pop_front();
    FaceHandle f;
    if (!cdt.is_face(face[0], face[1], face[2], f)) continue;  // already split
    Point point;
    FaceHandle location;
    if (!refinement_point(cdt, f, point, location, conflicts, zone_boundary)) continue;
    if (static_cast<double>(added.size()) > limit) throw std::logic_error("scaffold refinement does not terminate");
    const VertexHandle v = cdt.insert(point, CDT::FACE, location, 0);
    v->info() = first_id + static_cast<int>(added.size());
    added.push_back(point);
    // Every face created by the insertion is incident to v, and the conflict zone never crosses
    // a constraint: they all lie in the scaffold region.
    CDT::Face_circulator fc = cdt.incident_faces(v), done(fc);
    do {
      fc->info().level = kScaffoldLevel;
      if (face_area(fc) > max_area) queue.push_back(large_face(fc));
    } while (++fc != done);
  }
}

double polygon_area(const std::vector<Point>& points, std::size_t begin, std::size_t end) {
  double twice = 0;
  for (std::size_t k = begin; k < end; ++k) {
    const Point& p = points[k];
    const Point& q = points[k + 1 < end ? k + 1 : begin];
    twice += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * twice;
}

// The triangulation under construction. vertices[k] is the vertex of points[k]: the box samples
// [0, num_box), then the boundary loop.
struct Triangulation {
  CDT cdt;
  std::vector<Point> points;
  std::vector<VertexHandle> vertices;
  std::size_t num_box = 0;

  std::size_t num_loop() const { return points.size() - num_box; }
  VertexHandle box(std::size_t k) const { return vertices[k % num_box]; }
  VertexHandle loop(std::size_t k) const { return vertices[num_box + k % num_loop()]; }
};

// Box and loop as closed constraint polygons; InputError unless the loop is simple.
void insert_constraints(Triangulation& T, const std::vector<int>& loop) {
  for (std::size_t k = 0; k < T.num_box; ++k) T.cdt.insert_constraint(T.box(k), T.box(k + 1));
  const std::size_t nb = T.num_loop();
  for (std::size_t k = 0; k < nb; ++k) {
    try {
      T.cdt.insert_constraint(T.loop(k), T.loop(k + 1));
    } catch (const CDT::Intersection_of_constraints_exception&) {
      throw InputError("layout boundary is not simple: boundary edge " + edge_name(loop[k], loop[(k + 1) % nb]) +
                       " crosses or overlaps another boundary edge");
    }
  }
  // A boundary vertex lying on a boundary edge splits that constraint silently.
  for (std::size_t k = 0; k < nb; ++k)
    if (!is_constrained_edge(T.cdt, T.loop(k), T.loop(k + 1)))
      throw InputError("layout boundary is not simple: a boundary vertex lies on boundary edge " +
                       edge_name(loop[k], loop[(k + 1) % nb]));
}

// P lies to the left of a CCW loop; to the right (in the scaffold region) means P is reflected.
void check_counter_clockwise(const Triangulation& T) {
  FaceHandle f;
  int i;
  T.cdt.is_edge(T.loop(0), T.loop(1), f, i);
  const FaceHandle left = f->vertex(CDT::ccw(i)) == T.loop(0) ? f : f->neighbor(i);
  if (left->info().level == kScaffoldLevel) throw InputError("layout boundary is clockwise: the layout is reflected");
}

// Refinement only inserts strictly inside faces; if a constraint had been split anyway, the inner
// boundary would no longer be P's boundary.
void check_constraints_intact(const Triangulation& T) {
  std::size_t constrained = 0;
  for (const CDT::Edge& e : T.cdt.finite_edges())
    if (T.cdt.is_constrained(e)) ++constrained;
  bool intact = constrained == T.points.size();  // one edge per point on either closed polygon
  for (std::size_t k = 0; k < T.num_loop() && intact; ++k) intact = is_constrained_edge(T.cdt, T.loop(k), T.loop(k + 1));
  for (std::size_t k = 0; k < T.num_box && intact; ++k) intact = is_constrained_edge(T.cdt, T.box(k), T.box(k + 1));
  if (!intact) throw std::logic_error("scaffold refinement changed the constrained edges");
}

double mean_loop_edge_length(const Triangulation& T) {
  double sum = 0;
  for (std::size_t k = 0; k < T.num_loop(); ++k)
    sum += std::sqrt(CGAL::squared_distance(T.loop(k)->point(), T.loop(k + 1)->point()));
  return sum / static_cast<double>(T.num_loop());
}

Scaffold export_scaffold(const Triangulation& T, int n, const std::vector<Point>& added) {
  Scaffold S;
  S.num_mesh_vertices = n;
  S.points.resize(static_cast<Eigen::Index>(T.num_box + added.size()), 2);
  for (std::size_t k = 0; k < T.num_box; ++k) S.points.row(k) << T.points[k].x(), T.points[k].y();
  for (std::size_t k = 0; k < added.size(); ++k) S.points.row(T.num_box + k) << added[k].x(), added[k].y();
  S.box_vertices.resize(T.num_box);
  std::iota(S.box_vertices.begin(), S.box_vertices.end(), n);

  Eigen::Index num_faces = 0;
  for (FaceHandle f : T.cdt.finite_face_handles())
    if (f->info().level == kScaffoldLevel) ++num_faces;
  S.faces.resize(num_faces, 3);
  Eigen::Index row = 0;
  for (FaceHandle f : T.cdt.finite_face_handles()) {
    if (f->info().level != kScaffoldLevel) continue;
    for (int c = 0; c < 3; ++c) S.faces(row, c) = f->vertex(c)->info();  // CGAL faces are CCW
    ++row;
  }
  return S;
}

}  // namespace

Scaffold build_scaffold(const Eigen::MatrixX2d& UV, const std::vector<int>& boundary_loop,
                        const std::vector<Eigen::Vector2d>& contain, const ScaffoldOptions& options) {
  validate(UV, boundary_loop, contain, options);
  const int n = static_cast<int>(UV.rows());
  const std::size_t nb = boundary_loop.size();

  Triangulation T;
  T.points = box_samples(scaffold_box(UV, boundary_loop, contain, options.box_scale), options.samples_per_side);
  T.num_box = T.points.size();
  std::vector<int> ids(T.num_box + nb);
  std::iota(ids.begin(), ids.begin() + T.num_box, n);
  T.points.reserve(T.num_box + nb);
  for (std::size_t k = 0; k < nb; ++k) {
    T.points.emplace_back(UV(boundary_loop[k], 0), UV(boundary_loop[k], 1));
    ids[T.num_box + k] = boundary_loop[k];
  }
  T.vertices = insert_points(T.cdt, T.points, ids);
  insert_constraints(T, boundary_loop);
  mark_nesting_levels(T.cdt);
  check_counter_clockwise(T);

  std::vector<Point> added;
  if (std::isfinite(options.rho)) {
    const double l = mean_loop_edge_length(T);
    const double region_area =
        polygon_area(T.points, 0, T.num_box) - polygon_area(T.points, T.num_box, T.points.size());
    if (!std::isfinite(region_area))  // a point to contain near 1e200: refinement would never end
      throw InputError("scaffold: the box's area overflows double (a point to contain is too far away)");
    // Targets far from a small mesh would ask for (box side / l)² points (10^10 for a 9-vertex
    // grid pulled 10^6 edges away): beyond max(4n, kLargestTriangleCount) the triangles grow.
    const double max_triangles = std::max(4.0 * n, kLargestTriangleCount);
    refine(T.cdt, std::max(options.rho * l * l, region_area / max_triangles), n + static_cast<int>(T.num_box),
           region_area, added);
    check_constraints_intact(T);
  }
  return export_scaffold(T, n, added);
}

Eigen::MatrixX2d union_positions(const Eigen::MatrixX2d& UV, const Scaffold& S) {
  if (UV.rows() != S.num_mesh_vertices)
    throw InputError("union_positions: UV has " + std::to_string(UV.rows()) + " rows, the scaffold was built for " +
                     std::to_string(S.num_mesh_vertices));
  Eigen::MatrixX2d X(UV.rows() + S.points.rows(), 2);
  X.topRows(UV.rows()) = UV;
  X.bottomRows(S.points.rows()) = S.points;
  return X;
}

Eigen::MatrixXi union_faces(const Eigen::MatrixXi& F, const Scaffold& S) {
  if (F.rows() > 0 && F.cols() != 3) throw InputError("union_faces: F must have 3 columns");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) < 0 || F(f, c) >= S.num_mesh_vertices)
        throw InputError("union_faces: face " + std::to_string(f) + " has vertex " + std::to_string(F(f, c)) +
                         ", outside the scaffold's " + std::to_string(S.num_mesh_vertices) + " mesh vertices");
  Eigen::MatrixXi G(F.rows() + S.faces.rows(), 3);
  if (F.rows() > 0) G.topRows(F.rows()) = F;
  G.bottomRows(S.faces.rows()) = S.faces;
  return G;
}

}  // namespace injective_param
