// injective_param/mesh.hpp — the mesh type, Eigen views of it, and input validation.
//
//   Mesh             OpenMesh triangle mesh with double-precision points and per-vertex 2D texcoords.
//   ConstraintMap    vertex index (file order, 0-based) -> target (u, v).
//   build_mesh(V,F)  Mesh with vertex i = row i of V and face f = row f of F (orders preserved).
//                    Throws InputError for a face that OpenMesh cannot add (non-manifold edge or
//                    vertex, repeated corner, index out of range), naming the face and vertices,
//                    and for a non-finite coordinate.
//   vertices/faces/texcoords(mesh)   n×3, m×3, n×2 matrices in mesh order. InputError for a mesh
//                                    with deleted elements not yet garbage-collected (its indices
//                                    have holes), and texcoords for a mesh without texcoords.
//   set_texcoords(mesh, UV)          writes UV row i into vertex i's texcoord (requesting the
//                                    property if the mesh has none).
//   analyze_topology(F, n)           boundary loops, Euler characteristic, components, repeated
//                                    faces. InputError for an index outside [0, n) or an F that
//                                    is not m×3.
//   check_faces(F, n)                throws InputError unless F is m×3 (or empty) with every
//                                    index in [0, n), naming the first face at fault.
//   vertices_in_faces(F, n)          n flags: vertex v is a corner of some face (indices outside
//                                    [0, n) are skipped; n < 0 or F not m×3: InputError).
//   validate_disk_mesh(V, F)         throws InputError unless (V, F) is a usable disk: finite
//                                    coordinates of magnitude <= 1e25, faces spanning >= 1e-25,
//                                    manifold, one component, one boundary loop, χ = 1, no face
//                                    of zero 3D area (to rounding: height <= 1e-14 of its longest
//                                    edge). Returns warnings (unreferenced vertices, which get
//                                    UV (0, 0)) for the caller to print.
//   validate_constraints(F, n, C)    throws InputError for an index out of range, a vertex of no
//                                    face, a target that is not finite or beyond 1e25, or two
//                                    vertices sharing a target.
//   validate_for_solve(V, F, C)      what solve() adds (check does not: it verifies any layout
//                                    exactly): throws InputError for a face whose three corners
//                                    are constrained to a clockwise or collinear triangle (no
//                                    flip-free layout meets it), and when the layout would be too
//                                    small for double precision or a finite energy: no face may
//                                    be constrained to a triangle flat to rounding (has_zero_area);
//                                    two or more targets must span >= 1e-25 and >= 1e-9 of their
//                                    distance from the origin (largest |u| or |v|); a single
//                                    target must lie within 1e9 times the mesh's size of the origin.
//   faces_around_vertices(F, n)      each vertex's faces, in face order.
//   has_zero_area(a, b, c), turns_along(a, b, c, normal)   the rounding-aware tests of a 3D
//                                    triangle that validation and the polygon fanning use.
// For messages and the stages' own checks: largest_coordinate (1e25, the inputs' bound),
// largest_working_coordinate (1e100, between stages), within_range, supported_range and
// shortest_decimal (a bound spelled as a reader writes it).
#pragma once

#include <injective_param/errors.hpp>

#include <Eigen/Core>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <charconv>
#include <map>
#include <string>
#include <vector>

namespace injective_param {

// The largest |coordinate| of a vertex and |u|, |v| of a target that are accepted (validate_disk_mesh,
// validate_constraints; read_constraints names the line).
inline constexpr double largest_coordinate = 1e25;
// The largest |coordinate| the stages take from each other or from a direct caller (remove_flips,
// fit_similarity, PullPath): past largest_coordinate, since a scaffold's box and a fitted layout
// reach beyond the targets, and short of where the squares of differences overflow (1e154).
inline constexpr double largest_working_coordinate = 1e100;
// x in the fewest digits that read back as x, its exponent as a reader writes it ("1e25",
// "1e-9", "0.02"): messages spell the bounds from the constants they check against.
inline std::string shortest_decimal(double x) {
  char text[32];
  std::string s(text, std::to_chars(text, text + sizeof text, x).ptr);
  if (auto digit = s.find('e'); digit != std::string::npos) {  // "e+25" -> "e25", "e-09" -> "e-9"
    ++digit;
    if (s[digit] == '+') s.erase(digit, 1);
    else if (s[digit] == '-') ++digit;
    while (digit + 1 < s.size() && s[digit] == '0') s.erase(digit, 1);
  }
  return s;
}
// "the supported range (|u|, |v| <= 1e25)" for `coordinates` "|u|, |v|" and bound 1e25.
inline std::string supported_range(const std::string& coordinates, double bound) {
  return "the supported range (" + coordinates + " <= " + shortest_decimal(bound) + ")";
}
// Every entry of x finite and of magnitude <= bound (allFinite first: maxCoeff may pass over a NaN).
template <class Vector>
bool within_range(const Vector& x, double bound) {
  return x.allFinite() && x.cwiseAbs().maxCoeff() <= bound;
}

struct MeshTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  using TexCoord2D = OpenMesh::Vec2d;
  VertexAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::TexCoord2D);
  EdgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
using Mesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

using ConstraintMap = std::map<int, Eigen::Vector2d>;

Mesh build_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

Eigen::MatrixXd vertices(const Mesh& mesh);
Eigen::MatrixXi faces(const Mesh& mesh);
Eigen::MatrixX2d texcoords(const Mesh& mesh);
void set_texcoords(Mesh& mesh, const Eigen::MatrixX2d& UV);

struct Topology {
  int num_vertices = 0;            // including unreferenced ones
  int num_referenced_vertices = 0;
  int num_faces = 0;
  int num_edges = 0;
  int num_components = 0;          // over referenced vertices
  int num_boundary_loops = 0;
  int euler_characteristic = 0;    // V - E + F over referenced vertices
  int num_nonmanifold_edges = 0;   // edges with more than two faces
  int first_nonmanifold_edge[2] = {-1, -1};
  int num_misoriented_edges = 0;   // edges whose two faces traverse them in the same direction
  int first_misoriented_edge[2] = {-1, -1};
  int num_nonmanifold_vertices = 0;  // vertices whose faces form more than one fan
  int first_nonmanifold_vertex = -1;
  int num_duplicate_faces = 0;     // faces with the same three corners as an earlier face
  int first_duplicate_face[2] = {-1, -1};  // (earlier face, the face repeating it)
  std::vector<std::vector<int>> boundary_loops;  // each in face orientation (CCW for a CCW mesh);
                                                 // where faces disagree on it, each loop follows the
                                                 // face of its first edge
  bool is_disk() const {
    return num_duplicate_faces == 0 && num_nonmanifold_edges == 0 && num_misoriented_edges == 0 &&
           num_nonmanifold_vertices == 0 && num_components == 1 &&
           num_boundary_loops == 1 && euler_characteristic == 1;
  }
  std::string why_not_disk() const;  // empty when is_disk()
};
Topology analyze_topology(const Eigen::MatrixXi& F, int num_vertices);
void check_faces(const Eigen::MatrixXi& F, int num_vertices);
std::vector<bool> vertices_in_faces(const Eigen::MatrixXi& F, int num_vertices);
// The faces at each vertex, in face order (F's corners in range, as check_faces ensures): the
// fans that the stages' ring walks and local passes go round.
std::vector<std::vector<int>> faces_around_vertices(const Eigen::MatrixXi& F, int num_vertices);

std::vector<std::string> validate_disk_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);
// A 3D triangle of zero area to rounding: twice its area at most 1e-14 of its longest edge squared
// (so a sliver rounded to a line counts too). validate_disk_mesh refuses such faces.
bool has_zero_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);
// The same measure signed along a unit normal: abc turns that way by more than rounding (so it
// has no zero area either). The OBJ/OFF/PLY reader fans polygons with it.
bool turns_along(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 const Eigen::Vector3d& unit_normal);
void validate_constraints(const Eigen::MatrixXi& F, int num_vertices, const ConstraintMap& constraints);
void validate_for_solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const ConstraintMap& constraints);

}  // namespace injective_param
