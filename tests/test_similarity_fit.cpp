#include <injective_param/init.hpp>
#include <injective_param/similarity_fit.hpp>
#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>

#include <limits>
#include <random>

using namespace injective_param;

namespace {

double cost(const Similarity& T, const Eigen::MatrixX2d& UV, const ConstraintMap& constraints) {
  const Eigen::MatrixX2d moved = apply(T, UV);
  double sum = 0;
  for (const auto& [v, target] : constraints) sum += (moved.row(v).transpose() - target).squaredNorm();
  return sum;
}

}  // namespace

TEST_CASE("fit_similarity recovers an exact similarity", "[similarity_fit]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  Eigen::MatrixX2d UV(30, 2);
  for (int i = 0; i < 30; ++i) UV.row(i) << U(rng), U(rng);
  Similarity truth;
  truth.linear = std::polar(2.5, 0.7);
  truth.translation << 3, -1;
  const Eigen::MatrixX2d moved = apply(truth, UV);
  ConstraintMap constraints;
  for (int v : {1, 4, 9, 16, 25}) constraints[v] = moved.row(v).transpose();
  const Similarity fit = fit_similarity(UV, constraints);
  CHECK(std::abs(fit.linear - truth.linear) < 1e-12);
  CHECK((fit.translation - truth.translation).norm() < 1e-12);
  CHECK(cost(fit, UV, constraints) < 1e-20);
}

TEST_CASE("fit_similarity is the least-squares optimum", "[similarity_fit]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixX2d UV(12, 2);
    for (int i = 0; i < 12; ++i) UV.row(i) << U(rng), U(rng);
    ConstraintMap constraints;
    const int k = 2 + trial % 6;
    for (int j = 0; j < k; ++j) constraints[j] = Eigen::Vector2d(3 * U(rng), 3 * U(rng));
    SimilarityFitOptions unclamped;
    unclamped.min_relative_scale = 0;
    const Similarity fit = fit_similarity(UV, constraints, unclamped);
    const double best = cost(fit, UV, constraints);

    // Centroids coincide at the optimum.
    Eigen::Vector2d moved_mean = Eigen::Vector2d::Zero(), target_mean = Eigen::Vector2d::Zero();
    const Eigen::MatrixX2d moved = apply(fit, UV);
    for (const auto& [v, target] : constraints) moved_mean += moved.row(v).transpose(), target_mean += target;
    CHECK((moved_mean - target_mean).norm() < 1e-12 * k);

    // Brute force: a grid over scale and angle (translation optimal for each) is never better.
    for (int si = 1; si <= 60; ++si)
      for (int ai = 0; ai < 90; ++ai) {
        Similarity T;
        T.linear = std::polar(0.1 * si, 2 * M_PI * ai / 90);
        Eigen::Vector2d z = Eigen::Vector2d::Zero();
        for (const auto& [v, target] : constraints) z += target - apply(T, UV).row(v).transpose();
        T.translation = z / k;
        REQUIRE(cost(T, UV, constraints) >= best - 1e-12);
      }
    // Local perturbations of the optimum are never better either.
    for (const std::complex<double> d : {std::complex<double>(1e-4, 0), {0, 1e-4}, {-1e-4, 0}, {0, -1e-4}}) {
      Similarity T = fit;
      T.linear += d;
      CHECK(cost(T, UV, constraints) >= best);
      T = fit;
      T.translation.x() += d.real() + d.imag();
      CHECK(cost(T, UV, constraints) >= best);
    }
  }
}

TEST_CASE("fit_similarity with one constraint translates only", "[similarity_fit]") {
  Eigen::MatrixX2d UV(3, 2);
  UV << 0, 0, 1, 0, 0, 1;
  const Similarity fit = fit_similarity(UV, {{2, Eigen::Vector2d(5, 7)}});
  CHECK(fit.linear == std::complex<double>(1, 0));
  const Eigen::MatrixX2d moved = apply(fit, UV);
  CHECK(moved(2, 0) == 5);
  CHECK(moved(2, 1) == 7);
  CHECK(fit_similarity(UV, {}).linear == std::complex<double>(1, 0));
}

TEST_CASE("fit_similarity keeps the layout's orientation and a positive scale", "[similarity_fit]") {
  // Targets are the mirror image of the layout: the best similarity has scale ~0; the clamp
  // keeps it away from zero, and det > 0 always (no reflection).
  Eigen::MatrixX2d UV(4, 2);
  UV << 1, 0, 0, 1, -1, 0, 0, -1;
  ConstraintMap mirrored{{0, {1, 0}}, {1, {0, -1}}, {2, {-1, 0}}, {3, {0, 1}}};
  const Similarity fit = fit_similarity(UV, mirrored);
  CHECK(fit.scale() >= SimilarityFitOptions{}.min_relative_scale * (1 - 1e-15));
  Eigen::Matrix2d M;
  M << fit.linear.real(), -fit.linear.imag(), fit.linear.imag(), fit.linear.real();
  CHECK(M.determinant() > 0);
  // A triangle stays counter-clockwise.
  const Eigen::MatrixX2d moved = apply(fit, UV);
  const Eigen::Vector2d a = moved.row(0), b = moved.row(1), c = moved.row(2);
  CHECK((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() > 0);
}

TEST_CASE("the fitted similarity keeps a Tutte layout injective", "[similarity_fit]") {
  // A 6×6 grid of a curved patch, laid out by Tutte, constrained at three far-apart vertices.
  const int n = 6;
  Eigen::MatrixXd V(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) V.row(n * j + i) << i, j, 0.1 * i * i - 0.05 * j * j;
  Eigen::MatrixXi F(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = n * j + i;
      F.row(f++) << a, a + 1, a + n + 1;
      F.row(f++) << a, a + n + 1, a + n;
    }
  const Eigen::MatrixX2d P0 = tutte_embedding(V, F);
  const ConstraintMap constraints{{0, {-10, 3}}, {n - 1, {20, -4}}, {n * n - 1, {1, 40}}};
  const Eigen::MatrixX2d P = apply(fit_similarity(P0, constraints), P0);
  CHECK(verify(F, P0).injective);
  CHECK(verify(F, P).injective);
}

TEST_CASE("fit_similarity refuses a constrained vertex outside UV", "[similarity_fit]") {
  const Eigen::MatrixX2d UV = Eigen::MatrixX2d::Zero(3, 2);
  CHECK_THROWS_WITH(fit_similarity(UV, ConstraintMap{{3, {0, 0}}}), Catch::Contains("constrained vertex 3 out of range"));
  CHECK_THROWS_WITH(fit_similarity(UV, ConstraintMap{{-1, {0, 0}}}), Catch::Contains("constrained vertex -1 out of range"));
  // A target or position that is not finite (or beyond 1e100, toward where the sums overflow) gave a NaN fit.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(fit_similarity(UV, ConstraintMap{{1, {nan, 0}}}), Catch::Contains("constrained vertex 1 is not finite"));
  CHECK_THROWS_WITH(fit_similarity(UV, ConstraintMap{{1, {1e200, 0}}, {2, {0, 1}}}), Catch::Contains("supported range"));
  Eigen::MatrixX2d holed = UV;
  holed(2, 1) = nan;
  CHECK_THROWS_WITH(fit_similarity(holed, ConstraintMap{{2, {0, 0}}}), Catch::Contains("constrained vertex 2"));
}
