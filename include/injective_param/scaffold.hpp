// injective_param/scaffold.hpp — the scaffold S: a triangulation of the region between the
// layout's boundary and a fixed box, so that "P has no boundary self-intersection" becomes
// "P ∪ S has no flipped triangle".
//
//   S = build_scaffold(UV, boundary_loop, contain, opts)
//       UV              n×2 layout of P (globally injective where S is built from it).
//       boundary_loop   P's boundary vertex ids in order, counter-clockwise in UV
//                       (Topology::boundary_loops[0] of a CCW mesh).
//       contain         extra points the box must contain with margin (constraint targets).
//       Box: bounding box of the boundary loop's UVs and `contain` (the boundary of an injective
//       layout bounds it; unreferenced vertices do not count), each side at least 5% of the
//       longer one, scaled by opts.box_scale about its centre; opts.samples_per_side points per
//       side. Constrained Delaunay triangulation (CGAL, exact predicates) of the box with the
//       boundary loop as constrained edges, refined to triangle area <= rho·l² (l = mean
//       boundary edge length in UV; but at least region area / max(4n, 20 000), which only
//       targets very far from a small mesh reach) by interior points only (circumcentres, or
//       centroids near the constraints; a needle too thin for its centroid to round inside it
//       is left as is):
//       NO Steiner point on the inner boundary, whose vertices and edges stay exactly P's
//       boundary (checked after refinement; std::logic_error if not, which would be a bug).
//       Cost: rho = inf (SCAF's per-iteration scaffold) ~2 ms for a 1k-vertex boundary, ~15 ms
//       for 10k. With rho finite the number of interior points grows like (box side / l)²,
//       i.e. quadratically with the boundary length: ~3 µs per point.
//
// Union numbering: vertex i < n is P's vertex i; vertex n + k is S.points row k. The union layout
// is [UV; S.points], the union faces [F; S.faces]. S.faces use P's ids for inner-boundary vertices.
// Rows 0 .. 4(samples_per_side - 1) - 1 of S.points are the box samples, CCW from the lower-left
// corner; S.box_vertices are their union ids. Interior points follow. Output is deterministic.
//
// Throws InputError when the boundary loop is not a simple polygon in UV (crossing, overlapping
// or touching edges, a vertex on another edge, two vertices at one position, a vertex repeated,
// fewer than 3 vertices), when it is clockwise (P reflected), for an id out of range or a
// non-finite UV / contain point, a box whose area overflows double, and for options out of range
// (box_scale outside [1.001, 1e6], samples_per_side outside [2, 10000], rho <= 0).
#pragma once

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace injective_param {

struct ScaffoldOptions {
  double box_scale = 3.0;     // box = bounding box scaled about its centre (paper: 3×)
  int samples_per_side = 15;  // points per box side including corners (paper: n = 15)
  double rho = 200.0;         // max triangle area = rho · l², l = mean boundary edge length (paper: 200);
                              // infinity = no refinement (SCAF's per-iteration scaffold)
};

struct Scaffold {
  int num_mesh_vertices = 0;   // n: union ids below n are P's vertices
  Eigen::MatrixX2d points;     // scaffold-only vertices (box samples first, then interior points)
  Eigen::MatrixXi faces;       // CCW triangles in union numbering
  std::vector<int> box_vertices;  // union ids of the box vertices (fixed during optimization)
};

Scaffold build_scaffold(const Eigen::MatrixX2d& UV, const std::vector<int>& boundary_loop,
                        const std::vector<Eigen::Vector2d>& contain, const ScaffoldOptions& options = {});

// [UV; S.points] and [F; S.faces]: the union P ∪ S as one triangulation. union_positions throws
// InputError if UV.rows() != S.num_mesh_vertices; union_faces if F has an index outside it.
Eigen::MatrixX2d union_positions(const Eigen::MatrixX2d& UV, const Scaffold& S);
Eigen::MatrixXi union_faces(const Eigen::MatrixXi& F, const Scaffold& S);

// InputError naming the first option out of range, as `name`.field (build_scaffold checks its
// own; solve() checks Options::scaffold and Options::sd.scaffold up front).
void validate_options(const ScaffoldOptions& options, const std::string& name);

}  // namespace injective_param
