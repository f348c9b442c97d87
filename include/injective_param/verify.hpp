// injective_param/verify.hpp — exact certificate of global injectivity.
//
//   verify(V, F, UV, constraints, opts)   certificate of the layout UV (n×2) of the disk mesh
//                                   (V, F); opts.constraint_tolerance (1e-9, relative to the
//                                   layout's bounding-box diagonal) decides constraints_satisfied.
//   verify(F, UV)                   the same without 3D geometry or constraints: works on any
//                                   triangulation, e.g. the union of P and its scaffold.
//   count_nonpositive_triangles(F, X), nonpositive_triangles(F, X)   the orientation test alone:
//                                   how many, and which, triangles are not strictly positive.
//   to_json(certificate)            the certificate as a JSON object.
//
// Every yes/no answer uses exact orientation predicates (CGAL Epick) on the double UVs as given:
// a triangle passes only if its signed area is strictly positive; the boundary is simple only if
// no two boundary edges meet, except consecutive edges at their shared vertex.
//
// Why this certifies injectivity: for positive triangles, the number of triangles covering a
// point equals the winding number of the (oriented) boundary around it. A single simple boundary
// loop winds at most once, so no point is covered twice. With several loops (holes, several
// components) each CCW loop must additionally lie outside all other material (`nested_loops`).
// Cost O(n log n) (sorting plus box intersection), plus the pairs of boxes that overlap.
//
// Throws InputError for malformed input: F not m×3, an index out of range of UV, a face with a
// repeated corner, V not n×3 with n = UV rows or not finite, a constraint index out of range, a
// non-finite constraint target, or a constraint_tolerance that is negative or not finite. A NaN or infinite UV is not an input error: it makes the layout uncertified.
#pragma once

#include <injective_param/mesh.hpp>

#include <string>
#include <vector>

namespace injective_param {

struct Certificate {
  int num_faces = 0;
  int flipped = 0;                    // signed area < 0
  int degenerate = 0;                 // signed area == 0 (exactly), or a corner with a non-finite UV
  int first_bad_face = -1;            // first flipped or degenerate face, -1 if none
  int non_finite_vertices = 0;        // vertices of F whose UV has a NaN or infinite coordinate
  int boundary_edges = 0;             // edges with exactly one face
  int nonmanifold_edges = 0;          // edges with more than two faces, or two faces running the
                                      // same way (inconsistent orientation): not injective
  int nonmanifold_vertices = 0;       // boundary vertices without exactly one incoming and one
                                      // outgoing boundary edge (e.g. two fans touching at a vertex)
  int boundary_loops = 0;             // closed boundary curves (1 for a disk); 0 when non-manifold
                                      // vertices make the loops ambiguous
  int boundary_intersections = 0;     // pairs of boundary edges that meet illegally
  int first_intersection[4] = {-1, -1, -1, -1};  // first such pair (smallest edges), as directed
                                                 // edges a->b, c->d in face orientation
  bool simple_boundary = false;       // no illegal pair and every boundary vertex finite
  int nested_loops = 0;               // CCW loops covered by other material (one component on top
                                      // of another); checked only when everything above passes
  bool injective = false;             // all of the above clean, and num_faces > 0

  int num_constraints = 0;
  double max_constraint_residual = 0;           // max |uv_i - target_i|
  int worst_constraint = -1;                    // vertex index of that residual
  double max_relative_constraint_residual = 0;  // residual / diagonal of the bounding box of the
                                                // UVs used by F (1 if that diagonal is 0)
  bool constraints_satisfied = true;            // relative residual <= tolerance

  double sd_energy = 0;   // area-weighted mean of |J|^2 + |J^-1|^2 (4 = isometry); NaN without V,
                          // +inf when a face is degenerate in UV or the energy overflows double
  bool has_energy = false;

  bool success() const { return injective && constraints_satisfied; }
  // One line, e.g. "injective; 0 flipped, 0 degenerate, 0 boundary intersections; max constraint
  // residual 0 at vertex 17 (relative 0); SD energy 4.0123"; the first bad face and the first
  // crossing pair of boundary edges are named ("first: face 12").
  std::string summary() const;
};

struct VerifyOptions {
  double constraint_tolerance = 1e-9;  // relative to the layout's bounding-box diagonal
};

Certificate verify(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV,
                   const ConstraintMap& constraints, const VerifyOptions& options = {});
Certificate verify(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV);

// Exact number of triangles of F whose signed area in X is not strictly positive (flipped,
// degenerate, or with a non-finite corner): verify()'s orientation test alone, O(m), for the
// optimizers' inner loops.
int count_nonpositive_triangles(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X);
// The same test: the indices of those triangles, in increasing order.
std::vector<int> nonpositive_triangles(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X);

// Certificate as a JSON object (no trailing newline): one key per field (first_intersection as an
// array) plus "success"; doubles printed with %.17g, non-finite numbers as null.
std::string to_json(const Certificate& certificate);

}  // namespace injective_param
