// PullPath: as-rigid-as-possible interpolation of the constrained vertices' positions.
#include <injective_param/errors.hpp>
#include <injective_param/flip_removal.hpp>
#include <injective_param/pull_path.hpp>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <cmath>

namespace injective_param {

PullPath::PullPath(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to)
    : from_(from), to_(to) {
  if (from.size() != to.size())
    throw InputError("PullPath: " + std::to_string(from.size()) + " start points but " +
                     std::to_string(to.size()) + " end points");
  for (std::size_t i = 0; i < from.size(); ++i)
    if (!within_range(from[i], largest_working_coordinate) || !within_range(to[i], largest_working_coordinate))
      throw InputError("PullPath: point " + std::to_string(i) +
                       " is not finite or beyond " + supported_range("|u|, |v|", largest_working_coordinate));
  if (from.size() < 3) return;
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;  // index into from/to
  using Fb = CGAL::Triangulation_face_base_with_info_2<int, K>;    // index into triangles_
  using Delaunay = CGAL::Delaunay_triangulation_2<K, CGAL::Triangulation_data_structure_2<Vb, Fb>>;
  std::vector<std::pair<K::Point_2, int>> points;
  for (std::size_t i = 0; i < from.size(); ++i) points.push_back({K::Point_2(from[i].x(), from[i].y()), static_cast<int>(i)});
  Delaunay dt(points.begin(), points.end());
  // Coincident start points would leave one of them in no triangle: straight lines then.
  if (dt.number_of_vertices() != from.size()) return;

  std::vector<Delaunay::Face_handle> handles;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    f->info() = static_cast<int>(handles.size());
    handles.push_back(f);
    triangles_.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  }
  const std::size_t m = triangles_.size();
  std::vector<double> angle(m);
  theta_.assign(m, 0.0);
  weight_.assign(m, 0.0);
  stretch_.resize(m);
  gradients_.resize(m);
  double total = 0;
  for (std::size_t f = 0; f < m; ++f) {
    const auto& t = triangles_[f];
    Eigen::Matrix2d start, end;
    start << from[t[1]] - from[t[0]], from[t[2]] - from[t[0]];
    end << to[t[1]] - to[t[0]], to[t[2]] - to[t[0]];
    weight_[f] = 0.5 * std::abs(start.determinant());
    total += weight_[f];
    const Eigen::Matrix2d B = start.inverse();
    gradients_[f] = flip_removal_detail::gradient_rows(B);
    // The rotation of the polar decomposition is the phase of A's conformal part.
    const Eigen::Matrix2d A = end * B;
    angle[f] = std::atan2(A(1, 0) - A(0, 1), A(0, 0) + A(1, 1));
    stretch_[f] = Eigen::Rotation2Dd(-angle[f]).toRotationMatrix() * A;
  }
  for (double& w : weight_) w /= total;
  // Unwrap: each angle within half a turn of the neighbour it is reached from, so that two
  // triangles on either side of an edge turn the same way.
  std::vector<char> seen(m, 0);
  for (std::size_t start = 0; start < m; ++start) {
    if (seen[start]) continue;
    seen[start] = 1;
    theta_[start] = angle[start];
    std::vector<int> queue{static_cast<int>(start)};
    for (std::size_t k = 0; k < queue.size(); ++k) {
      const int f = queue[k];
      for (int e = 0; e < 3; ++e) {
        const Delaunay::Face_handle g = handles[f]->neighbor(e);
        if (dt.is_infinite(g)) continue;
        const int gi = g->info();
        if (seen[gi]) continue;
        seen[gi] = 1;
        double a = angle[gi];
        while (a - theta_[f] > M_PI) a -= 2 * M_PI;
        while (a - theta_[f] < -M_PI) a += 2 * M_PI;
        theta_[gi] = a;
        queue.push_back(gi);
      }
    }
  }
}

std::vector<Eigen::Vector2d> PullPath::at(double t) const {
  if (!(t >= 0 && t <= 1)) throw InputError("PullPath::at: t must be in [0, 1], got " + std::to_string(t));
  const int k = static_cast<int>(from_.size());
  std::vector<Eigen::Vector2d> x(k);
  if (triangles_.empty()) {
    for (int i = 0; i < k; ++i) x[i] = (1 - t) * from_[i] + t * to_[i];
    return x;
  }
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (int i = 0; i < k; ++i) centroid += (1 - t) * from_[i] + t * to_[i];
  centroid /= k;
  // min Σ_f w_f |J_f(x) - A_f(t)|², a sparse Laplacian system. The energy does not see
  // translations, so point 0 is pinned (the rest of the system is positive definite: the Delaunay
  // triangulation joins every point) and the result moved onto the centroid's straight line. A
  // dense solve (the translation fixed by a term on the mean, which fills the matrix) took 4.9 s
  // and 128 MB per waypoint at 4000 constrained vertices.
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(k, 2);
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    const Eigen::Matrix2d A = Eigen::Rotation2Dd(t * theta_[f]).toRotationMatrix() *
                              ((1 - t) * Eigen::Matrix2d::Identity() + t * stretch_[f]);
    const Eigen::Matrix3d local = weight_[f] * gradients_[f] * gradients_[f].transpose();
    const Eigen::Matrix<double, 3, 2> b = weight_[f] * gradients_[f] * A.transpose();
    for (int i = 0; i < 3; ++i) {
      rhs.row(triangles_[f][i]) += b.row(i);
      for (int j = 0; j < 3; ++j)
        if (triangles_[f][i] > 0 && triangles_[f][j] > 0)
          entries.emplace_back(triangles_[f][i] - 1, triangles_[f][j] - 1, local(i, j));
    }
  }
  Eigen::SparseMatrix<double> L(k - 1, k - 1);
  L.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor(L);
  const Eigen::MatrixXd X = factor.solve(rhs.bottomRows(k - 1));
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  x[0] = Eigen::Vector2d::Zero();
  for (int i = 1; i < k; ++i) x[i] = X.row(i - 1).transpose(), mean += x[i];
  mean /= k;
  for (Eigen::Vector2d& p : x) p += centroid - mean;
  return x;
}

}  // namespace injective_param
