// injective_param/init.hpp — an injective initial layout P0, without constraints.
//
//   UV = tutte_embedding(V, F, opts)   n×2. The boundary loop goes onto the unit circle, spaced
//                                      by 3D arc length, counter-clockwise for a CCW mesh; each
//                                      interior vertex is a positive-weight average of its
//                                      neighbours (Floater's mean-value weights by default).
//                                      Tutte/Floater: injective whenever the weights are
//                                      positive and the boundary is convex. Unreferenced
//                                      vertices are put at the origin.
//   stats = initial_layout(V, F, UV, opts, sd, control)   step 1 of the pipeline: UV = Tutte,
//                                      then opts.scaf_iterations of free-boundary SCAF
//                                      (sd_optimizer.hpp), which keeps it globally injective.
// Throws InputError unless (V, F) is a topological disk (see mesh.hpp), for V not n×3 or not
// finite, for a corner of exactly 180° (a face of zero area, which validate_disk_mesh refuses),
// and (initial_layout) for InitOptions out of range (validate_options).
#pragma once

#include <injective_param/detail/sparse_cholesky.hpp>
#include <injective_param/mesh.hpp>
#include <injective_param/sd_optimizer.hpp>
#include <injective_param/stage.hpp>

#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>

#include <cmath>
#include <string>
#include <vector>

namespace injective_param {

enum class TutteWeights {
  Uniform,    // w_ij = 1: symmetric system, ignores geometry
  MeanValue,  // Floater 2003: (tan(a/2) + tan(b/2)) / |x_i - x_j|, positive for any triangle
};

struct TutteOptions {
  TutteWeights weights = TutteWeights::MeanValue;  // less distortion for SCAF to remove
};

struct InitOptions {
  TutteOptions tutte;
  // Free-boundary SCAF iterations after Tutte: -1 = to convergence (relative_tolerance, at most
  // 1000 iterations, whatever SdOptions::max_iterations says), 0 = Tutte only. The final energy
  // does not depend on it (as the paper found), 5 was fastest end to end (docs/defaults.md),
  // except with fewer than two constraints: nothing then scales Tutte's unit circle to the mesh,
  // and step 7 grows or shrinks it slowly (a 1e-8 mesh with one constraint ends at energy 1e13).
  int scaf_iterations = 5;
  // Its stop on a small decrease, finer than step 7's (SdOptions::relative_tolerance): P0 is
  // where every later stage starts, and which cases end certified is chaotic in it.
  double relative_tolerance = 1e-5;
};

// InputError naming the first option out of range, as `name`.field (solve() checks Options::init
// up front with them; initial_layout and tutte_embedding check their own).
inline void validate_options(const TutteOptions& o, const std::string& name) {
  const int weights = static_cast<int>(o.weights);
  require_option(weights >= 0 && weights <= static_cast<int>(TutteWeights::MeanValue), name + ".weights",
                 "must be Uniform or MeanValue", weights);
}

inline void validate_options(const InitOptions& o, const std::string& name) {
  validate_options(o.tutte, name + ".tutte");
  require_option(o.scaf_iterations >= -1, name + ".scaf_iterations", "must be -1 (to convergence) or more",
                 o.scaf_iterations);
  require_option(o.relative_tolerance >= 0 && std::isfinite(o.relative_tolerance), name + ".relative_tolerance",
                 "must be finite and >= 0", o.relative_tolerance);
}

inline Eigen::MatrixX2d tutte_embedding(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                        const TutteOptions& options = {}) {
  const int n = static_cast<int>(V.rows());
  validate_options(options, "tutte_embedding: TutteOptions");  // another value would be taken as MeanValue
  if (V.cols() != 3) throw InputError("Tutte embedding: V must have 3 columns, has " + std::to_string(V.cols()));
  // Its weights would otherwise call a NaN angle straight, and products of coordinates beyond the
  // supported range overflow into one too (at 1e100: "a straight angle at vertex 0").
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    if (!within_range(V.row(v), largest_coordinate))
      throw InputError("Tutte embedding: vertex " + std::to_string(v) +
                       " is not finite or beyond " + supported_range("|x|", largest_coordinate));
  const Topology topology = analyze_topology(F, n);
  if (!topology.is_disk()) throw InputError("Tutte embedding needs a disk: " + topology.why_not_disk());
  const std::vector<int>& loop = topology.boundary_loops.front();

  Eigen::MatrixX2d UV = Eigen::MatrixX2d::Zero(n, 2);
  std::vector<int> unknown(n, -1);  // interior vertex -> column, -1 for boundary / unreferenced
  const std::vector<bool> referenced = vertices_in_faces(F, n);
  std::vector<bool> on_boundary(n, false);
  for (int v : loop) on_boundary[v] = true;
  int num_unknowns = 0;
  for (int v = 0; v < n; ++v)
    if (referenced[v] && !on_boundary[v]) unknown[v] = num_unknowns++;

  // Boundary on the unit circle, by arc length.
  const size_t nb = loop.size();
  std::vector<double> arc(nb + 1, 0.0);
  for (size_t k = 0; k < nb; ++k)
    arc[k + 1] = arc[k] + (V.row(loop[(k + 1) % nb]) - V.row(loop[k])).norm();
  for (size_t k = 0; k < nb; ++k) {
    const double angle = 2.0 * M_PI * arc[k] / arc[nb];
    UV.row(loop[k]) << std::cos(angle), std::sin(angle);
  }
  if (num_unknowns == 0) return UV;

  // Row i: sum_j w_ij (x_i - x_j) = 0 for interior i; boundary x_j moves to the right-hand side.
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::MatrixX2d rhs = Eigen::MatrixX2d::Zero(num_unknowns, 2);
  auto add_weight = [&](int i, int j, double w) {
    if (unknown[i] < 0) return;
    triplets.emplace_back(unknown[i], unknown[i], w);
    if (unknown[j] >= 0) triplets.emplace_back(unknown[i], unknown[j], -w);
    else rhs.row(unknown[i]) += w * UV.row(j);
  };
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int i = F(f, c), j = F(f, (c + 1) % 3), k = F(f, (c + 2) % 3);
      if (options.weights == TutteWeights::Uniform) {
        // Each interior edge is seen from two faces: half a weight from each.
        add_weight(i, j, 0.5);
        add_weight(i, k, 0.5);
        continue;
      }
      const Eigen::Vector3d eij = (V.row(j) - V.row(i)).transpose();
      const Eigen::Vector3d eik = (V.row(k) - V.row(i)).transpose();
      const double lij = eij.norm(), lik = eik.norm();
      // tan(theta/2) = |a x b| / (|a||b| + a.b) = (|a||b| - a.b) / |a x b|. The first form
      // cancels as theta -> pi (to 0/0 for a sliver whose corner is a straight angle in
      // rounding); past 1 + cos theta = 1e-5, where it still keeps 11 digits, the second.
      const double cross = eij.cross(eik).norm(), dot = eij.dot(eik), lengths = lij * lik;
      const double tan_half = lengths + dot >= 1e-5 * lengths ? cross / (lengths + dot) : (lengths - dot) / cross;
      if (!std::isfinite(tan_half))  // a straight angle: validate_disk_mesh refuses such a face
        throw InputError("Tutte embedding: face " + std::to_string(f) + " has a straight angle at vertex " +
                         std::to_string(i) + " (zero area)");
      add_weight(i, j, tan_half / lij);
      add_weight(i, k, tan_half / lik);
    }
  }
  Eigen::SparseMatrix<double> A(num_unknowns, num_unknowns);
  A.setFromTriplets(triplets.begin(), triplets.end());

  // Uniform weights give a symmetric positive definite system (a Laplacian with the boundary
  // eliminated): Cholesky. Mean-value weights are not symmetric: LU, which also takes over if
  // Cholesky finds the uniform system not numerically definite.
  Eigen::MatrixX2d X;
  detail::SparseCholesky cholesky;
  if (options.weights == TutteWeights::Uniform && cholesky.factorize(A)) {
    X = cholesky.solve(rhs);
  } else {
    Eigen::SparseLU<Eigen::SparseMatrix<double>> solver;
    solver.analyzePattern(A);
    solver.factorize(A);
    if (solver.info() != Eigen::Success)
      throw InputError("Tutte embedding: the linear system is singular (degenerate triangles?): " +
                       solver.lastErrorMessage());
    X = solver.solve(rhs);
  }
  for (int v = 0; v < n; ++v)
    if (unknown[v] >= 0) UV.row(v) = X.row(unknown[v]);
  return UV;
}

inline StageStats initial_layout(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::MatrixX2d& UV,
                                 const InitOptions& options, SdOptions sd, const StageControl& control = {}) {
  validate_options(options, "initial_layout: InitOptions");
  const auto start = StageControl::Clock::now();
  UV = tutte_embedding(V, F, options.tutte);
  StageStats stats;
  stats.energy_before = symmetric_dirichlet(V, F, UV);
  // Without an earlier iteration to go by, the first SCAF iteration would start whatever the time
  // left, and at scale one outlasts a short limit by seconds. The Tutte solve is the bound it goes
  // by: an iteration took 0.7, 0.8 and 0.4 times as long on the scaling set's 18k, 72k and 288k
  // vertices (0.14 / 0.9 / 2.7 s against 0.2 / 1.2 / 7.0 s).
  if (control.step_seconds == 0) control.step_seconds = seconds_since(start);
  if (options.scaf_iterations != 0) {
    sd.max_iterations = options.scaf_iterations > 0 ? options.scaf_iterations : 1000;
    sd.relative_tolerance = options.relative_tolerance;
    stats = sd_detail::scaf_loop(V, F, UV, {}, nullptr, 0, 0, sd, control, "init");
  } else {
    stats.energy_after = stats.energy_before;
  }
  stats.stage = "init";
  stats.seconds = seconds_since(start);
  return stats;
}

}  // namespace injective_param
