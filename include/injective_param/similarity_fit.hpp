// injective_param/similarity_fit.hpp — the rotation, uniform scale and translation that bring a
// layout's constrained vertices closest to their targets (Eq. 3–4 of the paper).
//
//   T = fit_similarity(UV, constraints, opts)   minimizes Σ_j |s R uv_j + t − target_j|² over
//                                         the constrained vertices j. In complex numbers z_j
//                                         (layout) and w_j (target): a = s e^{iθ} is the linear
//                                         least squares solution after both centroids are moved
//                                         to the origin, t = w̄ − a z̄ (the centroids coincide),
//                                         except that s is raised to at least
//                                         opts.min_relative_scale (0.5) times the targets' spread
//                                         over the layout's: targets that do not follow the
//                                         layout (s near 0) would shrink it to a point.
//                                         One constraint (or none): translation only.
//                                         InputError for a constrained vertex outside UV, a
//                                         target or position not finite or beyond 1e100, or an
//                                         option out of range.
//   apply(T, UV)                          s R uv + t for every row; orientation-preserving, so an
//                                         injective layout stays injective.
#pragma once

#include <injective_param/errors.hpp>
#include <injective_param/mesh.hpp>

#include <Eigen/Core>

#include <cmath>
#include <complex>

namespace injective_param {

struct Similarity {
  std::complex<double> linear{1.0, 0.0};  // s e^{iθ}
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  double scale() const { return std::abs(linear); }
  double angle() const { return std::arg(linear); }
};

struct SimilarityFitOptions {
  // The least-squares scale is the targets' spread over the layout's times their correlation,
  // ~0 when targets are uncorrelated with the layout (e.g. two vertices swapped, two pinned):
  // P0 would shrink to a dot inside a scaffold sized for the targets. Keep at least this
  // fraction of the spread ratio (finite, >= 0).
  double min_relative_scale = 0.5;
};

// InputError naming the option out of range, as `name`.field.
inline void validate_options(const SimilarityFitOptions& o, const std::string& name) {
  require_option(o.min_relative_scale >= 0 && std::isfinite(o.min_relative_scale), name + ".min_relative_scale",
                 "must be finite and >= 0", o.min_relative_scale);
}

inline Similarity fit_similarity(const Eigen::MatrixX2d& UV, const ConstraintMap& constraints,
                                 const SimilarityFitOptions& options = {}) {
  validate_options(options, "fit_similarity: SimilarityFitOptions");
  using C = std::complex<double>;
  Similarity T;
  for (const auto& [v, target] : constraints) {
    if (v < 0 || v >= UV.rows())
      throw InputError("fit_similarity: constrained vertex " + std::to_string(v) + " out of range (UV has " +
                       std::to_string(UV.rows()) + " rows)");
    if (!within_range(target, largest_working_coordinate) || !within_range(UV.row(v), largest_working_coordinate))
      throw InputError("fit_similarity: the target or the position of constrained vertex " + std::to_string(v) +
                       " is not finite or beyond " + supported_range("|u|, |v|", largest_working_coordinate));
  }
  if (constraints.empty()) return T;
  const double k = static_cast<double>(constraints.size());
  C z_mean = 0, w_mean = 0;
  for (const auto& [v, target] : constraints) {
    z_mean += C(UV(v, 0), UV(v, 1));
    w_mean += C(target.x(), target.y());
  }
  z_mean /= k;
  w_mean /= k;
  C cross = 0;
  double z_spread = 0, w_spread = 0;
  for (const auto& [v, target] : constraints) {
    const C z = C(UV(v, 0), UV(v, 1)) - z_mean, w = C(target.x(), target.y()) - w_mean;
    cross += std::conj(z) * w;
    z_spread += std::norm(z);
    w_spread += std::norm(w);
  }
  if (constraints.size() >= 2 && z_spread > 0) {
    T.linear = cross / z_spread;
    const double min_scale = options.min_relative_scale * std::sqrt(w_spread / z_spread);
    if (std::abs(T.linear) < min_scale)
      T.linear = std::polar(min_scale, std::abs(T.linear) > 0 ? std::arg(T.linear) : 0.0);
  }
  const C t = w_mean - T.linear * z_mean;
  T.translation = Eigen::Vector2d(t.real(), t.imag());
  return T;
}

inline Eigen::MatrixX2d apply(const Similarity& T, const Eigen::MatrixX2d& UV) {
  Eigen::Matrix2d M;
  M << T.linear.real(), -T.linear.imag(), T.linear.imag(), T.linear.real();
  return (UV * M.transpose()).rowwise() + T.translation.transpose();
}

}  // namespace injective_param
