// injective_param/sd_optimizer.hpp — symmetric Dirichlet (SD) distortion and its minimization.
//
//   RestShape rest = rest_shape(V, F)     per-face 3D area and the inverse of the face's edge
//                                         matrix in an isometric 2D frame of the triangle.
//   rest_shape(X2, F)                     the same for a 2D triangulation (rest = current shape).
//   concatenate(a, b)                     faces of a, then faces of b (P's, then the scaffold's).
//   face_jacobian(rest, F, UV, f)         2×2 Jacobian J of the map 3D triangle f -> UV.
//   symmetric_dirichlet(V, F, UV)         area-weighted mean of |J|_F^2 + |J^-1|_F^2 over faces;
//                                         4 for an isometry, +inf if a face is degenerate in UV.
//                                         Flipped faces contribute their (finite) value: the
//                                         energy is meaningful only for flip-free layouts.
//   symmetric_dirichlet(rest, F, UV)      the same from a RestShape made once.
#pragma once

#include <injective_param/detail/sparse_cholesky.hpp>
#include <injective_param/errors.hpp>
#include <injective_param/mesh.hpp>
#include <injective_param/scaffold.hpp>
#include <injective_param/stage.hpp>
#include <injective_param/verify.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/Sparse>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace injective_param {

struct RestShape {
  Eigen::VectorXd area;                            // 3D area per face
  std::vector<Eigen::Matrix2d> inverse_edges;      // inverse of [x1-x0, x2-x0] in the face frame
};

inline RestShape rest_shape(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  // A 2-column MatrixXd binds here, not to the 2D overload: refuse rather than read past rows.
  if (V.cols() != 3)
    throw InputError("rest_shape: V must have 3 columns, has " + std::to_string(V.cols()) +
                     " (pass a MatrixX2d for a 2D rest shape)");
  check_faces(F, static_cast<int>(V.rows()));
  RestShape rest;
  rest.area.resize(F.rows());
  rest.inverse_edges.resize(F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d p0 = V.row(F(f, 0)).transpose();
    const Eigen::Vector3d e1 = V.row(F(f, 1)).transpose() - p0;
    const Eigen::Vector3d e2 = V.row(F(f, 2)).transpose() - p0;
    const double l1 = e1.norm();
    const double x2 = e1.dot(e2) / l1;
    const double y2 = e1.cross(e2).norm() / l1;
    Eigen::Matrix2d edges;
    edges << l1, x2, 0.0, y2;
    rest.area(f) = 0.5 * l1 * y2;
    rest.inverse_edges[f] = edges.inverse();
  }
  return rest;
}

// The same for a 2D triangulation, rest = the current shape: its Jacobian starts at the identity
// (scaffold faces "as built"). Area is unsigned so that a weight is never negative.
inline RestShape rest_shape(const Eigen::MatrixX2d& X, const Eigen::MatrixXi& F) {
  check_faces(F, static_cast<int>(X.rows()));
  RestShape rest;
  rest.area.resize(F.rows());
  rest.inverse_edges.resize(F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Matrix2d edges;
    edges.col(0) = (X.row(F(f, 1)) - X.row(F(f, 0))).transpose();
    edges.col(1) = (X.row(F(f, 2)) - X.row(F(f, 0))).transpose();
    rest.area(f) = 0.5 * std::abs(edges.determinant());
    rest.inverse_edges[f] = edges.inverse();
  }
  return rest;
}

// Faces of a followed by faces of b (e.g. P's rest shape, then the scaffold's: union numbering).
inline RestShape concatenate(const RestShape& a, const RestShape& b) {
  RestShape rest;
  rest.area.resize(a.area.size() + b.area.size());
  rest.area << a.area, b.area;
  rest.inverse_edges = a.inverse_edges;
  rest.inverse_edges.insert(rest.inverse_edges.end(), b.inverse_edges.begin(), b.inverse_edges.end());
  return rest;
}

inline Eigen::Matrix2d face_jacobian(const RestShape& rest, const Eigen::MatrixXi& F,
                                     const Eigen::MatrixX2d& UV, Eigen::Index f) {
  const Eigen::RowVector2d u0 = UV.row(F(f, 0));
  Eigen::Matrix2d uv_edges;
  uv_edges.col(0) = (UV.row(F(f, 1)) - u0).transpose();
  uv_edges.col(1) = (UV.row(F(f, 2)) - u0).transpose();
  return uv_edges * rest.inverse_edges[f];
}

// |J|^2 + |J^-1|^2 = |J|^2 (1 + 1/det(J)^2) for 2×2 J.
inline double symmetric_dirichlet_density(const Eigen::Matrix2d& J) {
  const double det = J.determinant();
  if (det == 0.0) return std::numeric_limits<double>::infinity();
  return J.squaredNorm() * (1.0 + 1.0 / (det * det));
}

inline double symmetric_dirichlet(const RestShape& rest, const Eigen::MatrixXi& F,
                                  const Eigen::MatrixX2d& UV) {
  double weighted = 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    weighted += rest.area(f) * symmetric_dirichlet_density(face_jacobian(rest, F, UV, f));
  return weighted / rest.area.sum();
}

inline double symmetric_dirichlet(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                  const Eigen::MatrixX2d& UV) {
  if (UV.rows() != V.rows())
    throw InputError("symmetric_dirichlet: UV has " + std::to_string(UV.rows()) + " rows, V " + std::to_string(V.rows()));
  if (F.rows() == 0) throw InputError("symmetric_dirichlet: no faces");
  return symmetric_dirichlet(rest_shape(V, F), F, UV);
}

}  // namespace injective_param

// ---------------------------------------------------------------------------------------------
// Minimization (SCAF, Jiang–Schaefer–Panozzo 2017), implemented below.
//
//   stats = minimize_symmetric_dirichlet(V, F, UV, fixed, opts, control)
//       V, F    the disk mesh (3D rest shape). Throws InputError if it is not a disk, if F has an
//               index out of range, if V is not n×3 with n = UV rows, if V or UV is not finite,
//               if a fixed (or pulled) id is out of range, or if an option is (validate_options;
//               pull_to_targets: also a target that is not finite, a strength or tolerance).
//       UV      n×2, globally injective on entry; on return a layout of lower (never higher)
//               SD energy that is still globally injective (every accepted step leaves every
//               triangle of P ∪ S positive under a certified floating-point orientation filter).
//               A layout with a flipped or degenerate face is returned untouched (0 iterations).
//               build_scaffold throws InputError if the boundary of UV is not simple.
//       fixed   vertex ids that keep their exact bits (constraints); empty = free boundary, in
//               which case UV is first scaled about its centroid by the optimal uniform factor
//               (and its centroid moved to the origin when in place it would keep too few bits).
//       stats   history: mesh energy (symmetric_dirichlet's value) after each iteration;
//               energy_before/after likewise; flips_before/after: faces of P whose exact signed
//               area is <= 0; stopped_by_time when control expired.
//   Each iteration rebuilds a scaffold from the current boundary (build_scaffold with
//   opts.scaffold), adds the scaffold's SD energy with every scaffold face weighted
//   λ = opts.scaffold_weight · E_mesh / |S| (rest shape = the scaffold face as built), takes a
//   Newton-type step on P ∪ S with `fixed` and the box eliminated (opts.method), and a line search
//   that never leaves the flip-free set (start at min(1, 0.8·max_flip_free_step), Armijo
//   backtracking on mesh + scaffold energy). Stops when an exact Newton step lowers Φ by at most
//   opts.relative_tolerance, relative (Hybrid's SLIM steps never stop it; a small decrease from
//   a CG step is checked by an exact step first), after opts.max_iterations, or when control
//   expires.
//
//   stats = pull_to_targets(V, F, UV, targets, strength, tolerance, opts, control)
//       The same SCAF loop with every vertex free and Φ + w Σ_v |x_v - targets[v]|², w chosen each
//       iteration so that the pull term equals strength · E_mesh: the listed vertices travel
//       toward their targets through globally injective layouts only (the mesh energy may rise).
//       Stops when every one is within `tolerance`, when Σ|x - t|² has not dropped by 1% in 10
//       iterations (pull and distortion in balance, or the barrier in the way), after
//       opts.max_iterations, or when control expires. stats.stage = "pull".
//
//   t = max_flip_free_step(F, X, D)   largest t in (0, inf] such that every triangle of F keeps
//                                     positive area along X + s·D for s in [0, t): the smallest
//                                     positive root of det J(s) = c + b s + a s² over triangles
//                                     (the linear case a = 0 included); 0 if a triangle is not
//                                     positive at X already.
//   Per-face pieces, exposed for tests and other optimizers (vec(J) column-major):
//   symmetric_dirichlet_gradient(J) (2×2), symmetric_dirichlet_hessian(J, project) (4×4, PSD with
//   project), slim_proxy_hessian(J) (4×4), jacobian_operator(inverse_edges) (4×6: vec J = A·x).
// ---------------------------------------------------------------------------------------------

namespace injective_param {

// ---- largest flip-free step ------------------------------------------------------------------

// Smallest positive root of c + b t + a t² for c > 0; +inf when there is none.
inline double smallest_positive_root(double a, double b, double c) {
  const double inf = std::numeric_limits<double>::infinity();
  if (a == 0.0) return b < 0.0 ? -c / b : inf;  // linear: the case a naive quadratic solve misses
  double disc = b * b - 4.0 * a * c;
  // A double root (the triangle only touches zero area) may round to disc < 0: within the
  // rounding error of b² - 4ac, count it as a root, which keeps the bound conservative.
  const double rounding = 4.0 * std::numeric_limits<double>::epsilon() * (b * b + 4.0 * std::abs(a * c));
  if (disc < -rounding) return inf;
  disc = std::max(disc, 0.0);
  // q takes the sign of -b so that b + sign(b)·sqrt(disc) never cancels; the roots are q/a, c/q.
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  double t = inf;
  const double r1 = q / a;
  if (r1 > 0.0) t = std::min(t, r1);
  if (q != 0.0) {
    const double r2 = c / q;
    if (r2 > 0.0) t = std::min(t, r2);
  }
  return t;
}

// 0 when some triangle is already degenerate or flipped at X.
inline double max_flip_free_step(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& X,
                                 const Eigen::MatrixX2d& D) {
  check_faces(F, static_cast<int>(X.rows()));
  if (D.rows() != X.rows())
    throw InputError("max_flip_free_step: D has " + std::to_string(D.rows()) + " rows, X " + std::to_string(X.rows()));
  auto cross = [](const Eigen::RowVector2d& p, const Eigen::RowVector2d& q) {
    return p(0) * q(1) - p(1) * q(0);
  };
  double t = std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector2d e1 = X.row(F(f, 1)) - X.row(F(f, 0));
    const Eigen::RowVector2d e2 = X.row(F(f, 2)) - X.row(F(f, 0));
    const Eigen::RowVector2d d1 = D.row(F(f, 1)) - D.row(F(f, 0));
    const Eigen::RowVector2d d2 = D.row(F(f, 2)) - D.row(F(f, 0));
    const double c = cross(e1, e2);
    if (!(c > 0.0)) return 0.0;
    t = std::min(t, smallest_positive_root(cross(d1, d2), cross(e1, d2) + cross(d1, e2), c));
  }
  return t;
}

// ---- per-face derivatives ----------------------------------------------------------------------
// vec(J) is column-major: (J00, J10, J01, J11).

namespace sd_detail {
inline Eigen::Vector4d vec(const Eigen::Matrix2d& J) { return Eigen::Map<const Eigen::Vector4d>(J.data()); }
}  // namespace sd_detail

// ∂ψ/∂J for ψ = |J|² (1 + det⁻²): 2J(1 + det⁻²) - 2|J|² det⁻³ cof(J).
inline Eigen::Matrix2d symmetric_dirichlet_gradient(const Eigen::Matrix2d& J) {
  const double det = J.determinant(), s = J.squaredNorm();
  Eigen::Matrix2d cof;
  cof << J(1, 1), -J(1, 0), -J(0, 1), J(0, 0);
  return 2.0 * (1.0 + 1.0 / (det * det)) * J - 2.0 * s / (det * det * det) * cof;
}

// 4×4 Hessian of ψ w.r.t. vec(J). With project_psd, the result is the nearest PSD matrix, which
// for SD needs no eigen-solver (Smith, de Goes, Kim 2019): of the four eigenpairs — two scalings
// 2 + 6/σᵢ⁴, the "flip" 2 + 2(σ₁²+σ₁σ₂+σ₂²)/(σ₁σ₂)³ and the "twist"
// λ_T = 2 - 2(σ₁²-σ₁σ₂+σ₂²)/(σ₁σ₂)³ = 2 - 2(|J|² - det)/det³ — only the twist can be negative
// when det > 0. Its eigenvector is R₉₀·R/√2 with R the rotation of J's polar decomposition, so
// projecting = subtracting λ_T t tᵀ when λ_T < 0.
inline Eigen::Matrix4d symmetric_dirichlet_hessian(const Eigen::Matrix2d& J, bool project_psd = true) {
  const double det = J.determinant(), s = J.squaredNorm();
  const double inv = 1.0 / det, inv2 = inv * inv, inv3 = inv2 * inv;
  const Eigen::Vector4d j = sd_detail::vec(J);
  const Eigen::Vector4d g(J(1, 1), -J(0, 1), -J(1, 0), J(0, 0));  // ∂det/∂vec(J)
  Eigen::Matrix4d H = 2.0 * (1.0 + inv2) * Eigen::Matrix4d::Identity();
  H -= 4.0 * inv3 * (j * g.transpose() + g * j.transpose());
  H += 6.0 * s * inv2 * inv2 * g * g.transpose();
  // ∂²det/∂vec(J)²: only J00·J11 and J10·J01 pair up.
  const double c = 2.0 * s * inv3;
  H(0, 3) -= c;
  H(3, 0) -= c;
  H(1, 2) += c;
  H(2, 1) += c;
  if (!project_psd) return H;
  const double twist = 2.0 - 2.0 * (s - det) * inv3;
  if (twist < 0.0) {
    // Conformal part of J: (E, F) with J ≈ [[E, -F], [F, E]] + anticonformal; R = that / |(E, F)|.
    const double E = 0.5 * (J(0, 0) + J(1, 1)), Fc = 0.5 * (J(1, 0) - J(0, 1));
    const double q = std::sqrt(E * E + Fc * Fc) * std::sqrt(2.0);
    const Eigen::Vector4d t(-Fc / q, E / q, -E / q, -Fc / q);  // vec(R₉₀ R) / √2
    H -= twist * t * t.transpose();
  }
  return H;
}

// SLIM's proxy Hessian (Rabinovich et al. 2017) for SD: 2·blockdiag(W², W²) with
// W² = U diag(w₁, w₂) Uᵀ, wᵢ = ψ'(σᵢ) / (2(σᵢ - 1)) = (σᵢ + 1)(σᵢ² + 1)/σᵢ³ for ψ = σ² + σ⁻²
// (no singularity at σ = 1). Its gradient at the current J equals ψ's, so one Newton step on the
// proxy is SLIM's global step.
inline Eigen::Matrix4d slim_proxy_hessian(const Eigen::Matrix2d& J) {
  // Signed SVD from the conformal (E, F) and anticonformal (G, H) parts: U = Rot((α + β)/2).
  const double E = 0.5 * (J(0, 0) + J(1, 1)), Fc = 0.5 * (J(1, 0) - J(0, 1));
  const double G = 0.5 * (J(0, 0) - J(1, 1)), Hc = 0.5 * (J(1, 0) + J(0, 1));
  const double Q = std::hypot(E, Fc), R = std::hypot(G, Hc);
  const double theta = 0.5 * (std::atan2(Fc, E) + std::atan2(Hc, G));
  auto weight = [](double sigma) { return (sigma + 1.0) * (sigma * sigma + 1.0) / (sigma * sigma * sigma); };
  const Eigen::Vector2d u1(std::cos(theta), std::sin(theta)), u2(-u1(1), u1(0));
  const Eigen::Matrix2d W2 = weight(Q + R) * u1 * u1.transpose() + weight(Q - R) * u2 * u2.transpose();
  Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
  H.topLeftCorner<2, 2>() = 2.0 * W2;
  H.bottomRightCorner<2, 2>() = 2.0 * W2;
  return H;
}

// 4×6 matrix A with vec(J) = A · (u0x, u0y, u1x, u1y, u2x, u2y) for a face of inverse edge
// matrix B⁻¹: J = Σ_k u_k g_kᵀ with g_1, g_2 the rows of B⁻¹ and g_0 = -(g_1 + g_2).
inline Eigen::Matrix<double, 4, 6> jacobian_operator(const Eigen::Matrix2d& inverse_edges) {
  Eigen::Matrix<double, 3, 2> g;
  g.row(1) = inverse_edges.row(0);
  g.row(2) = inverse_edges.row(1);
  g.row(0) = -(g.row(1) + g.row(2));
  Eigen::Matrix<double, 4, 6> A = Eigen::Matrix<double, 4, 6>::Zero();
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) A(i + 2 * j, 2 * k + i) = g(k, j);
  return A;
}

// ---- SCAF minimization ---------------------------------------------------------------------------

// All three cost the same per iteration (one sparse Cholesky of the same pattern); they differ in
// how far one step goes. SLIM's proxy is exact for a face's scaling modes (its minimizer is
// σ = 1), so it makes large progress from a distorted start; Newton converges fast near the
// optimum but under-steps on the σ⁻² barrier far from it.
enum class SdMethod {
  ProjectedNewton,  // exact Hessian, negative twist mode clamped (Smith, de Goes, Kim 2019)
  Slim,             // SLIM's reweighted proxy (Rabinovich et al. 2017), SCAF's original solver
  Hybrid,           // SLIM until a step lowers Φ by hybrid_switch or less, then projected Newton
};

// Optional sink for per-phase wall time (seconds, accumulated), for benchmarks.
struct SdProfile {
  double scaffold = 0;     // build_scaffold + union + rest shapes
  double assembly = 0;     // gradient and Hessian
  double solve = 0;        // sparse Cholesky (symbolic + numeric) and back-substitution, or CG
  double line_search = 0;  // flip-free step bound + backtracking
  int iterations = 0;      // accepted steps
  int factorizations = 0;  // numeric factorizations (directions not from CG, plus failed attempts)
};

struct SdOptions {  // the measurements behind the defaults that are ours: docs/defaults.md
  SdMethod method = SdMethod::Hybrid;           // fastest in wall time on the examples ([.sd_bench])
  int max_iterations = 1000;                    // SCAF iterations (each rebuilds the scaffold)
  double relative_tolerance = 1e-4;             // stop when an exact step's (Φ_old - Φ_new)/Φ_old is at most
                                                // this; 0 = when a step lowers nothing (ours: the SCAF
                                                // paper runs a fixed count)
  double scaffold_weight = 0.01;                // λ·|S| = weight · E_mesh (SCAF: 1/100)
  ScaffoldOptions scaffold{3.0, 15, std::numeric_limits<double>::infinity()};  // SCAF: no refinement
  double hybrid_switch = 1e-3;                  // Hybrid: Newton once a SLIM step lowers Φ by this or less (relative)
  int pcg_iterations = 20;                      // CG steps per direction, preconditioned by the last factor,
                                                // before factoring anew; 0 = exact Newton (ours; solve()
                                                // uses it in step 7 only, see Options::sd)
  SdProfile* profile = nullptr;                 // optional per-phase timings (solve(): threads = 1)
};

// Whether `method` is one of SdMethod's values (an int cast to it may be none).
inline bool is_sd_method(SdMethod method) {
  return method == SdMethod::ProjectedNewton || method == SdMethod::Slim || method == SdMethod::Hybrid;
}

// InputError naming the first option out of range, as `name`.field (the SD stages check their
// own; solve() checks Options::sd up front).
inline void validate_options(const SdOptions& o, const std::string& name) {
  require_option(is_sd_method(o.method), name + ".method", "must be ProjectedNewton, Slim or Hybrid",
                 static_cast<int>(o.method));
  require_option(o.max_iterations >= 0, name + ".max_iterations", "must be >= 0", o.max_iterations);
  require_option(o.relative_tolerance >= 0 && std::isfinite(o.relative_tolerance), name + ".relative_tolerance",
                 "must be finite and >= 0", o.relative_tolerance);
  require_option(o.scaffold_weight >= 0 && std::isfinite(o.scaffold_weight), name + ".scaffold_weight",
                 "must be finite and >= 0", o.scaffold_weight);
  require_option(o.hybrid_switch >= 0 && std::isfinite(o.hybrid_switch), name + ".hybrid_switch",
                 "must be finite and >= 0", o.hybrid_switch);
  require_option(o.pcg_iterations >= 0, name + ".pcg_iterations", "must be >= 0", o.pcg_iterations);
  validate_options(o.scaffold, name + ".scaffold");
}

namespace sd_detail {

// Shewchuk's static filter for orient2d: true only when the float determinant is certainly
// positive, so that an accepted layout passes verify()'s exact test.
inline bool certainly_ccw(const Eigen::RowVector2d& a, const Eigen::RowVector2d& b,
                          const Eigen::RowVector2d& c) {
  const double left = (a(0) - c(0)) * (b(1) - c(1));
  const double right = (a(1) - c(1)) * (b(0) - c(0));
  const double eps = std::numeric_limits<double>::epsilon() * 0.5;
  return left - right > (3.0 + 16.0 * eps) * eps * (std::abs(left) + std::abs(right));
}

// The optimization problem of one SCAF iteration: P ∪ S with its weights and unknowns.
struct Problem {
  const Eigen::MatrixXi* F = nullptr;      // union faces; the first num_mesh_faces are P's
  const RestShape* rest = nullptr;         // union rest shapes (P: 3D, S: as built)
  Eigen::Index num_mesh_faces = 0;
  double mesh_area = 0;                    // Σ P areas: mesh energy = Σ a ψ / mesh_area
  double scaffold_lambda = 0;              // weight of each scaffold face
  std::vector<int> dof;                    // union vertex -> unknown, -1 when eliminated
  int num_free = 0;                        // free vertices: 2·num_free unknowns (x, y interleaved)
  const ConstraintMap* pull = nullptr;     // pull_to_targets: free vertices drawn to these targets
  double pull_weight = 0;                  // by pull_weight · Σ |x_v - target_v|²

  double face_weight(Eigen::Index f) const {
    return f < num_mesh_faces ? rest->area(f) / mesh_area : scaffold_lambda;
  }
  int corner_dof(Eigen::Index f, int k) const { return dof[(*F)(f, k)]; }  // -1: eliminated
};

struct Energy {
  double mesh = 0;   // area-weighted mean SD over P (symmetric_dirichlet's definition, same bits)
  double total = 0;  // mesh + λ Σ_S ψ; +inf unless every union face is certainly positive
};

inline Energy energy(const Problem& p, const Eigen::MatrixX2d& W) {
  const Eigen::MatrixXi& F = *p.F;
  const double inf = std::numeric_limits<double>::infinity();
  double mesh = 0, scaffold = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    if (!certainly_ccw(W.row(F(f, 0)), W.row(F(f, 1)), W.row(F(f, 2)))) return {inf, inf};
    const double psi = symmetric_dirichlet_density(face_jacobian(*p.rest, F, W, f));
    if (f < p.num_mesh_faces) mesh += p.rest->area(f) * psi;
    else scaffold += psi;
  }
  double pull = 0;
  if (p.pull)
    for (const auto& [v, target] : *p.pull) pull += (W.row(v).transpose() - target).squaredNorm();
  Energy e;
  e.mesh = mesh / p.mesh_area;
  e.total = e.mesh + p.scaffold_lambda * scaffold + p.pull_weight * pull;
  if (!std::isfinite(e.total)) e = {inf, inf};
  return e;
}

// Scratch space of assemble(), kept by the caller so that its arrays are not allocated (and
// page-faulted in) again every iteration.
struct AssemblyScratch {
  std::vector<int> start, later;        // per free vertex: the free vertices after it in a face
  std::vector<int> cursor, distinct;    // where the next one goes; how many differ, once sorted
  std::vector<char> in_face;            // free vertex is a corner of some face
};

// H's pattern (lower triangle, compressed, values zero) for p's unknowns: column 2u + r of free
// vertex u holds rows 2u + r (and 2u + 1 when r = 0), then 2w, 2w + 1 for each free vertex w > u
// that shares a face with u, in increasing w (scratch.later[start[u] ..][.. distinct[u]]).
// assemble() relies on this layout to find a face's entries without searching each one.
inline void hessian_pattern(const Problem& p, Eigen::SparseMatrix<double>& H, AssemblyScratch& scratch) {
  const Eigen::MatrixXi& F = *p.F;
  const int m = p.num_free;
  std::vector<int>& start = scratch.start;
  std::vector<int>& later = scratch.later;
  std::vector<int>& cursor = scratch.cursor;
  std::vector<int>& distinct = scratch.distinct;
  std::vector<char>& in_face = scratch.in_face;
  start.assign(m + 1, 0);
  in_face.assign(m, 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = p.corner_dof(f, k);
      if (a < 0) continue;
      in_face[a] = 1;
      for (int l = 0; l < k; ++l) {
        const int b = p.corner_dof(f, l);
        if (b >= 0) ++start[std::min(a, b) + 1];
      }
    }
  for (int d = 0; d < m; ++d) start[d + 1] += start[d];
  later.resize(start[m]);
  cursor.assign(start.begin(), start.end() - 1);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = p.corner_dof(f, k);
      if (a < 0) continue;
      for (int l = 0; l < k; ++l) {
        const int b = p.corner_dof(f, l);
        if (b >= 0) later[cursor[std::min(a, b)]++] = std::max(a, b);
      }
    }
  distinct.resize(m);
  Eigen::Index nnz = 0;
  for (int d = 0; d < m; ++d) {
    const auto first = later.begin() + start[d], last = later.begin() + start[d + 1];
    std::sort(first, last);
    distinct[d] = static_cast<int>(std::unique(first, last) - first);
    if (in_face[d]) nnz += 3 + 4 * static_cast<Eigen::Index>(distinct[d]);
  }
  H.resize(2 * m, 2 * m);
  H.resizeNonZeros(nnz);
  int* outer = H.outerIndexPtr();
  int* inner = H.innerIndexPtr();
  Eigen::Index q = 0;
  for (int d = 0; d < m; ++d)
    for (int r = 0; r < 2; ++r) {
      outer[2 * d + r] = static_cast<int>(q);
      if (!in_face[d]) continue;
      for (int row = 2 * d + r; row < 2 * d + 2; ++row) inner[q++] = row;
      for (int j = start[d]; j < start[d] + distinct[d]; ++j) inner[q++] = 2 * later[j], inner[q++] = 2 * later[j] + 1;
    }
  outer[2 * m] = static_cast<int>(q);
  // -0.0 + x is x for every x, +0.0 included: each slot (every one has a term) then holds its
  // first term exactly, as setFromTriplets's would, even when that term is -0.0.
  std::fill(H.valuePtr(), H.valuePtr() + nnz, -0.0);
}

// Gradient and (PSD) Hessian of the total energy over the unknowns; lower triangle only.
// H is built in place: hessian_pattern first, then each face's 6×6 block added into its slots
// in face order, the pull's diagonal last. Every entry thus sums its terms in the order
// setFromTriplets would sum a list of them (at most one per face), so H has the same bits, without
// that list (21 entries per face) and its sort: scaling L3 (18k vertices) took 6.64 s against 6.90,
// with peak RSS 84 MB against 125, and gave the same layout.
inline void assemble(const Problem& p, const Eigen::MatrixX2d& W, SdMethod method,
                     Eigen::SparseMatrix<double>& H, Eigen::VectorXd& gradient, AssemblyScratch& scratch) {
  const Eigen::MatrixXi& F = *p.F;
  const int m = p.num_free;
  hessian_pattern(p, H, scratch);
  const int* outer = H.outerIndexPtr();
  double* value = H.valuePtr();
  // Where free vertex w sits among free vertex u's later neighbours (w > u), so that the entries
  // coupling them follow from the pattern's layout: one search per face edge.
  auto position = [&](int u, int w) {
    const auto first = scratch.later.begin() + scratch.start[u];
    return static_cast<int>(std::lower_bound(first, first + scratch.distinct[u], w) - first);
  };

  gradient = Eigen::VectorXd::Zero(2 * m);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    std::array<int, 6> index;
    bool any = false;
    for (int k = 0; k < 3; ++k) {
      const int d = p.corner_dof(f, k);
      index[2 * k] = d < 0 ? -1 : 2 * d;
      index[2 * k + 1] = d < 0 ? -1 : 2 * d + 1;
      any = any || d >= 0;
    }
    if (!any) continue;
    std::array<std::array<int, 3>, 3> later_position{};  // of the later corner, for a pair of free corners
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < k; ++l) {
        const int a = p.corner_dof(f, k), b = p.corner_dof(f, l);
        if (a >= 0 && b >= 0) later_position[k][l] = later_position[l][k] = position(std::min(a, b), std::max(a, b));
      }
    const Eigen::Matrix<double, 4, 6> A = jacobian_operator(p.rest->inverse_edges[f]);
    const Eigen::Matrix2d J = face_jacobian(*p.rest, F, W, f);
    const Eigen::Matrix4d K = method == SdMethod::Slim ? slim_proxy_hessian(J)
                                                       : symmetric_dirichlet_hessian(J, true);
    const double w = p.face_weight(f);
    const Eigen::Matrix<double, 6, 6> local_H = w * (A.transpose() * K * A);
    const Eigen::Matrix<double, 6, 1> local_g = w * (A.transpose() * vec(symmetric_dirichlet_gradient(J)));
    for (int a = 0; a < 6; ++a) {
      if (index[a] < 0) continue;
      gradient(index[a]) += local_g(a);
      for (int b = 0; b < 6; ++b) {
        const int row = index[a], col = index[b];
        if (col < 0 || col > row) continue;
        // hessian_pattern's layout: column 2u + r holds 2u + r (.. 2u + 1), then 2w, 2w + 1 per w > u.
        const int slot = a / 2 == b / 2 ? outer[col] + (row - col)
                                         : outer[col] + 2 - col % 2 + 2 * later_position[a / 2][b / 2] + row % 2;
        value[slot] += local_H(a, b);
      }
    }
  }
  if (p.pull)
    for (const auto& [v, target] : *p.pull) {
      const int d = p.dof[v];
      if (d < 0) continue;
      // Its diagonal is in the pattern only if it is a corner of some face (every free vertex
      // is: movable means referenced, and scaffold points are triangulated).
      if (!scratch.in_face[d]) throw std::logic_error("sd_optimizer: a pulled vertex is in no face");
      for (int r = 0; r < 2; ++r) {
        gradient(2 * d + r) += 2 * p.pull_weight * (W(v, r) - target(r));
        value[outer[2 * d + r]] += 2 * p.pull_weight;  // the diagonal comes first in its column
      }
    }
}

// A nested-dissection order of P's movable vertices (those below num_mesh_vertices that are
// unknowns of p) for the coupling of p's union faces (P's edges and the scaffold's, which join
// boundary vertices across the hole), computed at a SCAF run's first iteration and kept: the scaffold, rebuilt every iteration, changes H's pattern only
// around P's boundary, so the order stays good, while CHOLMOD's own would be recomputed at every
// change (and AMD's fill grows much faster than nested dissection's on large meshes).
inline std::vector<int> movable_vertex_order(const Problem& p, int num_mesh_vertices) {
  const Eigen::MatrixXi& F = *p.F;
  std::vector<int> column(num_mesh_vertices, -1), vertex;
  for (int v = 0; v < num_mesh_vertices; ++v)
    if (p.dof[v] >= 0) column[v] = static_cast<int>(vertex.size()), vertex.push_back(v);
  std::vector<Eigen::Triplet<double>> edges;
  edges.reserve(static_cast<std::size_t>(F.rows()) * 3 + vertex.size());
  for (std::size_t k = 0; k < vertex.size(); ++k) edges.emplace_back(k, k, 1.0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int u = F(f, c), w = F(f, (c + 1) % 3);
      if (u >= static_cast<int>(column.size()) || w >= static_cast<int>(column.size())) continue;
      const int a = column[u], b = column[w];
      if (a >= 0 && b >= 0) edges.emplace_back(std::max(a, b), std::min(a, b), 1.0);
    }
  const auto size = static_cast<Eigen::Index>(vertex.size());
  Eigen::SparseMatrix<double> pattern(size, size);
  pattern.setFromTriplets(edges.begin(), edges.end());
  std::vector<int> order;
  order.reserve(vertex.size());
  for (int k : detail::SparseCholesky::nested_dissection(pattern)) order.push_back(vertex[k]);
  return order;
}

// H's column order for one iteration: P's movable vertices in `order`, then the scaffold's free
// vertices (few: they go last), two columns (x, y) per vertex.
inline std::vector<int> unknown_order(const Problem& p, const std::vector<int>& order, int num_mesh_vertices) {
  std::vector<int> columns;
  columns.reserve(2 * static_cast<std::size_t>(p.num_free));
  for (int v : order)
    if (p.dof[v] >= 0) columns.push_back(2 * p.dof[v]), columns.push_back(2 * p.dof[v] + 1);
  for (std::size_t v = num_mesh_vertices; v < p.dof.size(); ++v)
    if (p.dof[v] >= 0) columns.push_back(2 * p.dof[v]), columns.push_back(2 * p.dof[v] + 1);
  return columns;
}

// The Newton (or SLIM) direction from a sparse Cholesky factorization (CHOLMOD, see
// detail/sparse_cholesky.hpp) in the columns' nested-dissection order (above), which redoes the
// symbolic analysis only when the pattern of H changed: near convergence the scaffold's
// connectivity, hence H's pattern, is usually the same from one iteration to the next.
struct DirectionSolver {
  detail::SparseCholesky cholesky;
  std::vector<int> vertex_order;  // of P's movable vertices, from the first union it saw
  double order_flops = 0;         // factorization cost when vertex_order was first used
  int pcg_iterations = 0;         // SdOptions::pcg_iterations
  Eigen::Index factored_rows = -1;
  int factorizations = 0;
  bool refactor_next = false;     // factor at the next solve: CG needed over half its budget, the
                                  // method changed, a stop rule wants an exact step, or the line
                                  // search shortened an inexact one (scaf_loop)
  bool last_from_cg = false;      // the last direction is inexact

  // Inexact Newton: CG on H d = -g preconditioned by the factor of an earlier iteration, to
  // a relative residual of forcing_term (Dembo, Eisenstat, Steihaug: any forcing term below 1
  // converges). Between SCAF iterations H changes little, and a CG step (one solve with the
  // factor) costs less than a factorization. Every CG iterate from d = 0 is a descent direction
  // for a positive definite H; one that runs out of budget is dropped all the same, since a
  // factor that slow to precondition is worth replacing now.
  // Why so loose a forcing term: a solve with a large supernodal factor is memory-bound, a tenth
  // of a factorization (scaling L4, 72k vertices: 23 ms against 0.24 s), so the ten CG steps
  // that 0.1 took cost as much as factoring anew; and the exact step buys little, since along it
  // the SD energy falls about twice as far as its quadratic model says. Against 0.1 (feasible
  // set, 2026-12-22): step 7 -28% time (1697 -> 2011 iterations), energies from -0.3% to +0.35%,
  // median -0.01%; at L4 -31%; 0.9 gained 3% more but moved energies up to -0.5%. With the
  // refactoring after a shortened inexact step (scaf_loop): step 7 -31% time on the feasible set,
  // energies within ±0.1%.
  static constexpr double forcing_term = 0.7;
  bool preconditioned_cg(const Eigen::SparseMatrix<double>& H, const Eigen::VectorXd& gradient,
                         Eigen::VectorXd& direction) {
    const auto A = H.selfadjointView<Eigen::Lower>();
    direction = Eigen::VectorXd::Zero(gradient.size());
    Eigen::VectorXd residual = -gradient;
    Eigen::VectorXd z = cholesky.solve(residual);
    Eigen::VectorXd search = z;
    double rz = residual.dot(z);
    const double goal = forcing_term * gradient.norm();
    for (int k = 0; k < pcg_iterations; ++k) {
      const Eigen::VectorXd Aq = A * search;
      const double curvature = search.dot(Aq);
      if (!(curvature > 0)) return false;
      const double alpha = rz / curvature;
      direction += alpha * search;
      residual -= alpha * Aq;
      if (residual.norm() <= goal) {
        refactor_next = k + 1 > pcg_iterations / 2;
        return true;
      }
      z = cholesky.solve(residual);
      const double rz_next = residual.dot(z);
      search = z + (rz_next / rz) * search;
      rz = rz_next;
    }
    return false;
  }

  // Newton direction -H⁻¹g; false if the factorization fails even with a small diagonal shift
  // (H is PSD and, with the box fixed, definite in exact arithmetic) or if it is not a descent.
  // With pcg_iterations > 0, CG on the old factor first when the unknowns are the factored ones:
  // P's movable vertices only, as with an unrefined scaffold (a refined one brings new vertices
  // every iteration, whose count alone says nothing).
  bool solve(const Problem& p, int num_mesh_vertices, const Eigen::SparseMatrix<double>& H,
             const Eigen::VectorXd& gradient, Eigen::VectorXd& direction) {
    const bool mesh_unknowns_only = std::none_of(p.dof.begin() + std::min<std::ptrdiff_t>(num_mesh_vertices, p.dof.size()),
                                                 p.dof.end(), [](int d) { return d >= 0; });
    last_from_cg = pcg_iterations > 0 && !refactor_next && cholesky.ok() && mesh_unknowns_only &&
                   H.rows() == factored_rows && preconditioned_cg(H, gradient, direction) &&
                   direction.allFinite() && direction.dot(gradient) < 0.0;
    if (last_from_cg) return true;
    refactor_next = false;
    factored_rows = H.rows();
    ++factorizations;
    if (vertex_order.empty()) vertex_order = movable_vertex_order(p, num_mesh_vertices);
    const std::vector<int> columns = unknown_order(p, vertex_order, num_mesh_vertices);
    const int analyses = cholesky.analyses();
    const bool factored = cholesky.factorize(H, 0.0, &columns) ||
                          cholesky.factorize(H, 1e-10 * H.diagonal().cwiseAbs().maxCoeff(), &columns);
    // Once the layout has moved far from where the order was made (a Tutte circle unfolding),
    // the scaffold couples other boundary vertices and the fill grows: order again next time.
    if (cholesky.analyses() != analyses) {
      if (order_flops == 0) order_flops = cholesky.flops();
      else if (cholesky.flops() > 1.25 * order_flops) vertex_order.clear(), order_flops = 0;
    }
    if (!factored) return false;
    direction = -cholesky.solve(gradient);
    return direction.allFinite() && direction.dot(gradient) < 0.0;
  }
};

// Update of the free rows only, so that eliminated vertices keep their exact bits.
inline Eigen::MatrixX2d step(const Problem& p, const Eigen::MatrixX2d& W, const Eigen::VectorXd& direction,
                             double t) {
  Eigen::MatrixX2d out = W;
  for (Eigen::Index v = 0; v < W.rows(); ++v) {
    const int d = p.dof[v];
    if (d < 0) continue;
    out(v, 0) = W(v, 0) + t * direction(2 * d);
    out(v, 1) = W(v, 1) + t * direction(2 * d + 1);
  }
  return out;
}


// Free boundary only: scale UV about its centroid by the exact minimizer over uniform scalings,
// s = (Σ a|J⁻¹|² / Σ a|J|²)^¼ (ψ(sJ) = s²|J|² + s⁻²|J⁻¹|²). A Tutte layout on the unit circle is
// typically far too small; Newton on the σ⁻² barrier would need many damped steps to grow it,
// which this does in closed form. Scaling keeps every orientation, so injectivity is preserved.
// In place, a mesh far smaller than its layout's distance from the origin keeps few bits of its
// coordinates (a 1e-16 mesh from the unit circle rounds to a point): when more than 20 would go,
// the centroid moves to the origin as well (a free boundary makes translation free).
// Returns the new energy (the old one, with UV untouched, unless it is lower).
inline double rescale_optimally(const RestShape& rest, const Eigen::MatrixXi& F, Eigen::MatrixX2d& UV,
                                double energy) {
  double stretch = 0, inverse = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Matrix2d J = face_jacobian(rest, F, UV, f);
    const double det = J.determinant();
    stretch += rest.area(f) * J.squaredNorm();
    inverse += rest.area(f) * J.squaredNorm() / (det * det);
  }
  const double scale = std::sqrt(std::sqrt(inverse / stretch));
  if (!std::isfinite(scale) || scale <= 0.0) return energy;
  const std::vector<bool> referenced = vertices_in_faces(F, static_cast<int>(UV.rows()));
  Eigen::RowVector2d centre = Eigen::RowVector2d::Zero();
  int count = 0;
  for (Eigen::Index v = 0; v < UV.rows(); ++v)
    if (referenced[v]) centre += UV.row(v), ++count;
  centre /= count;
  double reach = 0;  // of the scaled layout from its centroid
  for (Eigen::Index v = 0; v < UV.rows(); ++v)
    if (referenced[v]) reach = std::max(reach, scale * (UV.row(v) - centre).cwiseAbs().maxCoeff());
  const Eigen::RowVector2d at = centre.cwiseAbs().maxCoeff() <= 0x1p20 * reach ? centre : Eigen::RowVector2d::Zero();
  Eigen::MatrixX2d scaled = UV;
  for (Eigen::Index v = 0; v < UV.rows(); ++v)
    if (referenced[v]) scaled.row(v) = at + scale * (UV.row(v) - centre);
  const double scaled_energy = symmetric_dirichlet(rest, F, scaled);
  if (!(scaled_energy < energy) || count_nonpositive_triangles(F, scaled) > 0) return energy;
  UV = scaled;
  return scaled_energy;
}

inline double seconds_between(StageControl::Clock::time_point a, StageControl::Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace sd_detail

// Why the mesh energy never increases although the scaffold changes every iteration: at the
// start of an iteration every scaffold face is at its rest shape, where ψ = 4 is ψ's minimum
// (σ² + σ⁻² ≥ 2 per singular value). An accepted step lowers Φ = E_mesh + λ Σ_S ψ on that
// scaffold, and Σ_S ψ cannot have decreased, so E_mesh decreased. The line search also checks
// E_mesh directly, so that rounding cannot break the guarantee.
namespace sd_detail {

// The SCAF loop of minimize_symmetric_dirichlet and pull_to_targets: with `pull`, the pulled
// vertices are free and Φ gains w·Σ|x - t|², w = pull_strength·E_mesh / Σ|x - t|² at the start of
// each iteration, so that the pull tightens as the vertices arrive.
inline StageStats scaf_loop(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::MatrixX2d& UV,
                            const std::vector<int>& fixed, const ConstraintMap* pull, double pull_strength,
                            double pull_tolerance, const SdOptions& options, const StageControl& control,
                            const char* stage) {
  using Clock = StageControl::Clock;
  const auto start = Clock::now();
  StageStats stats;
  stats.stage = stage;  // also the name progress reports: "init", "pull" or "sd_optimizer"
  const int n = static_cast<int>(UV.rows());
  if (V.rows() != n) throw InputError("sd_optimizer: V and UV have different numbers of rows");
  if (V.cols() != 3) throw InputError("sd_optimizer: V must have 3 columns, has " + std::to_string(V.cols()));
  validate_options(options, std::string(stage) + ": SdOptions");
  for (int v : fixed)
    if (v < 0 || v >= n) throw InputError("sd_optimizer: fixed vertex " + std::to_string(v) + " out of range");
  if (!V.allFinite() || !UV.allFinite()) throw InputError(std::string(stage) + ": V or UV has a non-finite entry");
  if (pull) {
    for (const auto& [v, target] : *pull) {
      if (v < 0 || v >= n) throw InputError("pull_to_targets: vertex " + std::to_string(v) + " out of range");
      if (!target.allFinite()) throw InputError("pull_to_targets: the target of vertex " + std::to_string(v) + " is not finite");
    }
    require_option(pull_strength > 0 && std::isfinite(pull_strength), "pull_to_targets: strength",
                   "must be positive and finite", pull_strength);
    require_option(pull_tolerance >= 0 && std::isfinite(pull_tolerance), "pull_to_targets: tolerance",
                   "must be finite and >= 0", pull_tolerance);
  }
  const Topology topology = analyze_topology(F, n);
  if (!topology.is_disk()) throw InputError("sd_optimizer needs a disk: " + topology.why_not_disk());
  const std::vector<int>& loop = topology.boundary_loops.front();

  const RestShape mesh_rest = rest_shape(V, F);
  std::vector<bool> movable(n, false);  // referenced and not fixed
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) movable[F(f, k)] = true;
  for (int v : fixed) movable[v] = false;

  stats.flips_before = count_nonpositive_triangles(F, UV);
  double mesh_energy = symmetric_dirichlet(mesh_rest, F, UV);
  stats.energy_before = mesh_energy;
  auto finish = [&]() {
    stats.flips_after = count_nonpositive_triangles(F, UV);
    stats.energy_after = mesh_energy;
    stats.seconds = seconds_since(start);
    return stats;
  };
  // The flip-free line search has nowhere to start from a flipped layout.
  if (stats.flips_before > 0 || !std::isfinite(mesh_energy)) return finish();
  if (control.expired()) {
    stats.stopped_by_time = true;
    return finish();
  }
  if (fixed.empty() && !pull) mesh_energy = sd_detail::rescale_optimally(mesh_rest, F, UV, mesh_energy);
  double closest = std::numeric_limits<double>::infinity();  // pull: smallest Σ|x - t|² so far
  int closest_iteration = 0;

  Eigen::SparseMatrix<double> H;
  sd_detail::AssemblyScratch scratch;
  Eigen::VectorXd gradient, direction;
  sd_detail::DirectionSolver solver;
  solver.pcg_iterations = options.pcg_iterations;
  SdMethod method = options.method == SdMethod::Hybrid ? SdMethod::Slim : options.method;
  Clock::time_point previous_start;
  double reported = 0;  // the progress reported so far, never lowered
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    auto t0 = Clock::now();
    // No iteration starts that, taking as long as the last one, would end past the deadline
    // (the first goes by the last iteration of the previous run, if any).
    if (iteration > 0) control.step_seconds = sd_detail::seconds_between(previous_start, t0);
    previous_start = t0;
    if (control.expires_within(control.step_seconds)) {
      stats.stopped_by_time = true;
      break;
    }
    const Scaffold S = build_scaffold(UV, loop, {}, options.scaffold);
    const Eigen::MatrixX2d W = union_positions(UV, S);
    const Eigen::MatrixXi UF = union_faces(F, S);
    const RestShape rest = concatenate(mesh_rest, rest_shape(W, S.faces));

    sd_detail::Problem problem;
    problem.F = &UF;
    problem.rest = &rest;
    problem.num_mesh_faces = F.rows();
    problem.mesh_area = mesh_rest.area.sum();
    problem.scaffold_lambda =
        S.faces.rows() > 0 ? options.scaffold_weight * mesh_energy / static_cast<double>(S.faces.rows()) : 0.0;
    if (pull) {
      double sum = 0, largest = 0;
      for (const auto& [v, target] : *pull) {
        const double d2 = (UV.row(v).transpose() - target).squaredNorm();
        sum += d2, largest = std::max(largest, std::sqrt(d2));
      }
      if (largest <= pull_tolerance) break;
      // Stalled: the pull and the distortion are in balance (or the barrier blocks the way).
      if (sum < 0.99 * closest) closest = sum, closest_iteration = iteration;
      if (iteration - closest_iteration >= 10) break;
      problem.pull = pull;
      problem.pull_weight = pull_strength * mesh_energy / sum;
    }
    problem.dof.assign(W.rows(), -1);
    std::vector<bool> is_free(W.rows(), true);
    for (int v = 0; v < n; ++v) is_free[v] = movable[v];
    for (int v : S.box_vertices) is_free[v] = false;
    for (Eigen::Index v = 0; v < W.rows(); ++v)
      if (is_free[v]) problem.dof[v] = problem.num_free++;
    auto t1 = Clock::now();

    const sd_detail::Energy current = sd_detail::energy(problem, W);
    sd_detail::assemble(problem, W, method, H, gradient, scratch);
    auto t2 = Clock::now();
    const int factorizations_before = solver.factorizations;
    const bool descent = problem.num_free > 0 && solver.solve(problem, n, H, gradient, direction);
    auto t3 = Clock::now();

    // Flip-free backtracking line search (Armijo) from min(1, 0.8 t_max).
    double accepted_t = 0;  // the step the line search took; 0 = none
    sd_detail::Energy next;
    Eigen::MatrixX2d W_next;
    if (descent && std::isfinite(current.total)) {
      Eigen::MatrixX2d D = Eigen::MatrixX2d::Zero(W.rows(), 2);
      for (Eigen::Index v = 0; v < W.rows(); ++v)
        if (problem.dof[v] >= 0) D.row(v) << direction(2 * problem.dof[v]), direction(2 * problem.dof[v] + 1);
      const double slope = gradient.dot(direction);
      double t = std::min(1.0, 0.8 * max_flip_free_step(UF, W, D));
      for (int trial = 0; trial < 60 && t > 0.0; ++trial, t *= 0.5) {
        W_next = sd_detail::step(problem, W, direction, t);
        next = sd_detail::energy(problem, W_next);
        if (next.total <= current.total + 1e-4 * t * slope && (pull || next.mesh <= mesh_energy)) {
          accepted_t = t;
          break;
        }
      }
    }
    auto t4 = Clock::now();
    const bool accepted = accepted_t > 0;
    if (options.profile) {
      options.profile->scaffold += sd_detail::seconds_between(t0, t1);
      options.profile->assembly += sd_detail::seconds_between(t1, t2);
      options.profile->solve += sd_detail::seconds_between(t2, t3);
      options.profile->line_search += sd_detail::seconds_between(t3, t4);
      if (accepted) ++options.profile->iterations;
      options.profile->factorizations += solver.factorizations - factorizations_before;
    }
    // A stop on an inexact step says as much about the stale factor as about convergence: the
    // same iteration again with an exact step decides.
    if (!accepted && solver.last_from_cg) {
      solver.refactor_next = true;
      continue;
    }
    if (!accepted) break;  // converged to rounding, or no descent direction
    // An inexact step the line search had to shorten says the old factor no longer models H: with
    // the loose forcing term, CG on it would still "converge" and keep leading astray (at the
    // 100-iteration cap, mushroom.fold.2 ended at 3.2 times 0.1's energy; with this rule, 1.002).
    if (solver.last_from_cg && accepted_t < 1.0) solver.refactor_next = true;

    UV = W_next.topRows(n);
    mesh_energy = next.mesh;
    stats.history.push_back(mesh_energy);
    ++stats.iterations;
    const double decrease = (current.total - next.total) / current.total;
    const bool still_slim = options.method == SdMethod::Hybrid && method == SdMethod::Slim;
    const bool tolerance_applies = !still_slim && !pull;  // Hybrid: Newton gets its turn
    // At tolerance 0, a step that lowered nothing (rounding: the line search accepts no change)
    // is the end as well.
    const bool small = tolerance_applies && !(decrease > options.relative_tolerance);
    const bool converged = small && !solver.last_from_cg;
    // A descent usually stops on the tolerance long before max_iterations: how far a full Newton
    // step's relative decrease has fallen toward the tolerance, on a log scale, tells better how
    // far along it is (SLIM's steps answer to hybrid_switch, and a shortened step's decrease says
    // little). Short of 1 until the step that stops it.
    double fraction = static_cast<double>(iteration + 1) / options.max_iterations;
    if (tolerance_applies && accepted_t == 1.0 && decrease > 0 && options.relative_tolerance > 0 &&
        options.relative_tolerance < 1)
      fraction = std::max(fraction, std::min(0.99, std::log(decrease) / std::log(options.relative_tolerance)));
    reported = std::max(reported, converged ? 1.0 : fraction);
    control.report(stage, reported);
    if (still_slim && !(decrease > options.hybrid_switch)) {  // at 0: once a SLIM step lowers nothing
      method = SdMethod::ProjectedNewton;
      solver.refactor_next = true;  // a factor of SLIM's proxy preconditions the Hessian poorly
    }
    if (converged) break;
    if (small) solver.refactor_next = true;  // an inexact step: an exact one decides
  }
  return finish();
}

}  // namespace sd_detail

inline StageStats minimize_symmetric_dirichlet(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                               Eigen::MatrixX2d& UV, const std::vector<int>& fixed,
                                               const SdOptions& options = {},
                                               const StageControl& control = {}) {
  return sd_detail::scaf_loop(V, F, UV, fixed, nullptr, 0, 0, options, control, "sd_optimizer");
}

inline StageStats pull_to_targets(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::MatrixX2d& UV,
                                  const ConstraintMap& targets, double strength, double tolerance,
                                  const SdOptions& options = {}, const StageControl& control = {}) {
  return sd_detail::scaf_loop(V, F, UV, {}, &targets, strength, tolerance, options, control, "pull");
}

}  // namespace injective_param
