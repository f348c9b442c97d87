// injective_param/pull_path.hpp — as-rigid-as-possible paths for the constrained vertices.
//
//   PullPath path(from, to)   from, to: k points each, the constrained vertices where the pull
//                             starts (the fitted P0) and their targets. Triangulates `from`
//                             (Delaunay, CGAL) and splits each triangle's affine map from → to
//                             into a rotation R(θ) and a symmetric stretch S.
//   points = path.at(t)       t in [0, 1]: the k points at time t; at(0) = from, at(1) = to (to
//                             rounding). Each triangle's map at time t is R(tθ)((1 - t)I + tS), the
//                             angles unwrapped across neighbouring triangles, and the points are
//                             the least-squares fit to those maps with their centroid moving on a
//                             straight line (Alexa, Cohen-Or, Levin, "As-rigid-as-possible shape
//                             interpolation", 2000). Fewer than 3 points, all on a line, or two
//                             start points coinciding: straight lines.
// InputError when from and to differ in size, a point is not finite or beyond 1e100, or t is
// outside [0, 1].
//
// Why: two constrained vertices a few edges apart that trade places meet head-on on straight
// lines, and the pull stalls with the mesh between them crushed; along these paths they turn
// around each other instead.
// Where it does not help: a triangle whose map reverses orientation has no rotation–stretch
// split (its S has a negative eigenvalue), so it passes through a flat triangle on the way. A
// mirrored arrangement lies entirely on the mirror's axis at t = 1/2, and a close pair that
// trades places among far-away points (rather than among neighbours, which turn it) meets almost
// head-on (0.0002 of their distance, against 0.49 inside a 3×3 grid). In the benchmark the
// mirrored cases all certify before this route; all 8 fold failures are cyclic trades.
// Interpolating the length and the shortest turn of each Delaunay edge instead (least squares
// weighted by 1/length², so that a close pair turns around its midpoint whatever its neighbours
// do) certified none of 9 fold and 8 dense benchmark failures as the only route (feb9c62). The
// fold ones shift every constrained vertex onto another's position, 13–56% of the diagonal away
// (patch-01.fold.1): along that path, in 20 legs, each waypoint up to t = 0.8 was reached while
// the mesh energy rose from 5 to 206, and the pull stalled before t = 0.85.
#pragma once

#include <Eigen/Core>

#include <array>
#include <vector>

namespace injective_param {

class PullPath {
 public:
  PullPath(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to);
  std::vector<Eigen::Vector2d> at(double t) const;

 private:
  std::vector<Eigen::Vector2d> from_, to_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<double> theta_, weight_;
  std::vector<Eigen::Matrix2d> stretch_;
  std::vector<Eigen::Matrix<double, 3, 2>> gradients_;  // of the hat functions over `from`
};

}  // namespace injective_param
