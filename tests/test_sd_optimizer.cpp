// Tests of sd_optimizer.hpp: flip-free step bound, SD derivatives, and the SCAF loop on the
// example meshes (Tutte start, free boundary and with fixed vertices).
#include <injective_param/init.hpp>
#include <injective_param/io.hpp>
#include <injective_param/sd_optimizer.hpp>
#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <thread>

using namespace injective_param;

namespace {

double signed_area2(const Eigen::MatrixX2d& X, int a, int b, int c) {
  const Eigen::RowVector2d e1 = X.row(b) - X.row(a), e2 = X.row(c) - X.row(a);
  return e1(0) * e2(1) - e1(1) * e2(0);
}

// One CCW triangle (0,0), (1,0), (0,1) and a direction per vertex.
struct OneTriangle {
  Eigen::MatrixXi F = (Eigen::MatrixXi(1, 3) << 0, 1, 2).finished();
  Eigen::MatrixX2d X = (Eigen::MatrixX2d(3, 2) << 0, 0, 1, 0, 0, 1).finished();
  Eigen::MatrixX2d D = Eigen::MatrixX2d::Zero(3, 2);
  double det_at(double t) const { return signed_area2(X + t * D, 0, 1, 2); }
};

Eigen::Matrix2d random_positive_jacobian(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (;;) {
    Eigen::Matrix2d J;
    J << u(rng), u(rng), u(rng), u(rng);
    if (J.determinant() > 0.1) return J;
  }
}

double sd_density(const Eigen::Matrix2d& J) { return symmetric_dirichlet_density(J); }

std::string data_path(const std::string& name) { return std::string(INJECTIVE_PARAM_DATA_DIR) + "/" + name; }

const char* const kExampleMeshes[] = {"saddle.obj", "sphere_cap.off", "wavy_disk.ply", "cylinder_270.obj",
                                      "bumpy_square.obj"};

// Grid disk (rows × cols vertices) on a bumpy height field; stands in for a large input.
MeshData generated_disk(int rows, int cols) {
  MeshData m;
  m.V.resize(rows * cols, 3);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const double x = 2.0 * j / (cols - 1) - 1.0, y = 2.0 * i / (rows - 1) - 1.0;
      m.V.row(i * cols + j) << x, y, 0.4 * std::exp(-4.0 * (x * x + y * y)) + 0.1 * std::sin(3 * x) * y;
    }
  m.F.resize(2 * (rows - 1) * (cols - 1), 3);
  int f = 0;
  for (int i = 0; i + 1 < rows; ++i)
    for (int j = 0; j + 1 < cols; ++j) {
      const int a = i * cols + j, b = a + 1, c = a + cols, d = c + 1;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  return m;
}

bool non_increasing(const std::vector<double>& history, double start) {
  double previous = start;
  for (double e : history) {
    if (e > previous) return false;
    previous = e;
  }
  return true;
}

}  // namespace

// ---- max_flip_free_step -------------------------------------------------------------------------

TEST_CASE("max_flip_free_step: linear collapse (a = 0)", "[sd_optimizer]") {
  OneTriangle tri;
  tri.D.row(2) << 0.0, -1.0;  // apex moves onto the base: det = 1 - t
  const double t = max_flip_free_step(tri.F, tri.X, tri.D);
  CHECK(t == Approx(1.0).epsilon(1e-15));
  CHECK(tri.det_at(0.999 * t) > 0.0);
  CHECK(tri.det_at(1.001 * t) < 0.0);

  tri.D.row(2) << 5.0, -0.25;  // shearing does not matter, only the height: t = 4
  CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == Approx(4.0).epsilon(1e-15));
}

TEST_CASE("max_flip_free_step: quadratic collapses", "[sd_optimizer]") {
  OneTriangle tri;
  SECTION("b = 0: det = 1 - t^2") {
    tri.D.row(1) << 0.0, 1.0;
    tri.D.row(2) << 1.0, 0.0;
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == Approx(1.0).epsilon(1e-15));
  }
  SECTION("det = 1 - t - t^2: golden ratio") {
    tri.D.row(1) << -1.0, 1.0;
    tri.D.row(2) << 1.0, 0.0;
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == Approx((std::sqrt(5.0) - 1.0) / 2.0).epsilon(1e-15));
  }
  SECTION("two positive roots: det = (1 - t)(1 - 2t), smaller one wins") {
    tri.D.row(1) << -1.0, 0.0;
    tri.D.row(2) << 0.0, -2.0;
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == Approx(0.5).epsilon(1e-15));
  }
  SECTION("nearly linear: tiny a keeps the small root accurate") {
    // det = 1 - (1 - 1e-20) t - 1e-20 t^2: (-b - sqrt(b^2 - 4ac)) / 2a would cancel to 0.
    tri.D.row(2) << 0.0, -1.0;
    tri.D.row(1) << 1e-20, 0.0;
    const double t = max_flip_free_step(tri.F, tri.X, tri.D);
    CHECK(t == Approx(1.0).epsilon(1e-12));
    CHECK(tri.det_at(0.999999 * t) > 0.0);
  }
}

TEST_CASE("max_flip_free_step: no collapse gives infinity", "[sd_optimizer]") {
  const double inf = std::numeric_limits<double>::infinity();
  OneTriangle tri;
  SECTION("complex roots: det = 1 + t^2") {
    tri.D.row(1) << 0.0, -1.0;
    tri.D.row(2) << 1.0, 0.0;
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == inf);
  }
  SECTION("growth: det = (1 + t)^2, negative roots") {
    tri.D.row(1) << 1.0, 0.0;
    tri.D.row(2) << 0.0, 1.0;
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == inf);
  }
  SECTION("translation") {
    tri.D.rowwise() = Eigen::RowVector2d(3.0, -7.0);
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == inf);
  }
  SECTION("double root: straight path to the half-turned triangle passes through a point") {
    // x + t(-2x) = 0 at t = 1/2 for centred coordinates: det = (1 - 2t)^2.
    const Eigen::RowVector2d centroid = tri.X.colwise().mean();
    for (int v = 0; v < 3; ++v) tri.D.row(v) = -2.0 * (tri.X.row(v) - centroid);
    CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == Approx(0.5).epsilon(1e-12));
  }
  SECTION("zero direction") { CHECK(max_flip_free_step(tri.F, tri.X, tri.D) == inf); }
}

TEST_CASE("max_flip_free_step: minimum over faces, 0 for a degenerate start", "[sd_optimizer]") {
  // Two triangles sharing the edge 1-2: moving vertex 3 collapses the second one at t = 1/2.
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 1, 3, 2;
  Eigen::MatrixX2d X(4, 2);
  X << 0, 0, 1, 0, 0, 1, 1, 1;
  Eigen::MatrixX2d D = Eigen::MatrixX2d::Zero(4, 2);
  D.row(3) << -1.0, -1.0;  // towards the segment 1-2 (reached at t = 1/2)
  D.row(0) << -0.1, 0.0;   // first triangle grows
  CHECK(max_flip_free_step(F, X, D) == Approx(0.5).epsilon(1e-15));

  X.row(3) << 0.5, 0.5;  // second triangle degenerate at the start
  CHECK(max_flip_free_step(F, X, D) == 0.0);
}

// ---- SD derivatives --------------------------------------------------------------------------------

TEST_CASE("SD gradient and Hessian match finite differences", "[sd_optimizer]") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix2d J = random_positive_jacobian(rng);
    const Eigen::Matrix2d G = symmetric_dirichlet_gradient(J);
    const Eigen::Matrix4d H = symmetric_dirichlet_hessian(J, false);
    const double h = 1e-6;
    for (int k = 0; k < 4; ++k) {
      Eigen::Matrix2d Jp = J, Jm = J;
      Jp.data()[k] += h;
      Jm.data()[k] -= h;
      const double fd = (sd_density(Jp) - sd_density(Jm)) / (2 * h);
      CHECK(G.data()[k] == Approx(fd).epsilon(1e-6).margin(1e-6));
      const Eigen::Matrix2d dG = (symmetric_dirichlet_gradient(Jp) - symmetric_dirichlet_gradient(Jm)) / (2 * h);
      for (int l = 0; l < 4; ++l) CHECK(H(l, k) == Approx(dG.data()[l]).epsilon(1e-5).margin(1e-5));
    }
  }
}

TEST_CASE("projected SD Hessian is the nearest PSD matrix (analytic twist clamp)", "[sd_optimizer]") {
  std::mt19937 rng(11);
  int clamped = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix2d J = random_positive_jacobian(rng);
    const Eigen::Matrix4d H = symmetric_dirichlet_hessian(J, false);
    const Eigen::Matrix4d P = symmetric_dirichlet_hessian(J, true);
    // Reference: clamp the negative eigenvalues of the exact Hessian numerically.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(H);
    const Eigen::Vector4d clamped_values = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::Matrix4d reference = eig.eigenvectors() * clamped_values.asDiagonal() * eig.eigenvectors().transpose();
    const double scale = H.norm();
    CHECK((P - reference).norm() <= 1e-9 * scale);
    if (eig.eigenvalues().minCoeff() < 0.0) ++clamped;
    CHECK(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(P).eigenvalues().minCoeff() >= -1e-9 * scale);
    // Only the twist mode can be indefinite for SD: at most one negative eigenvalue.
    CHECK((eig.eigenvalues().array() < -1e-12 * scale).count() <= 1);
  }
  CHECK(clamped > 0);  // the sample did exercise the clamp
}

TEST_CASE("SLIM proxy Hessian is positive definite, 8·I at a rotation", "[sd_optimizer]") {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix2d J = random_positive_jacobian(rng);
    const Eigen::Matrix4d H = slim_proxy_hessian(J);
    CHECK((H - H.transpose()).norm() <= 1e-12 * H.norm());
    CHECK(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(H).eigenvalues().minCoeff() > 0.0);
    // W² = U diag(w) Uᵀ: its eigenvalues are w(σ1), w(σ2) with w(s) = (s+1)(s²+1)/s³.
    Eigen::JacobiSVD<Eigen::Matrix2d> svd(J, Eigen::ComputeFullU);
    auto w = [](double s) { return (s + 1) * (s * s + 1) / (s * s * s); };
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> block(H.topLeftCorner<2, 2>() / 2.0);
    const Eigen::Vector2d expected(std::min(w(svd.singularValues()(0)), w(svd.singularValues()(1))),
                                   std::max(w(svd.singularValues()(0)), w(svd.singularValues()(1))));
    CHECK(block.eigenvalues()(0) == Approx(expected(0)).epsilon(1e-10));
    CHECK(block.eigenvalues()(1) == Approx(expected(1)).epsilon(1e-10));
    // The eigenvector of w(σ1) is J's first left singular vector.
    const double s1 = svd.singularValues()(0), s2 = svd.singularValues()(1);
    if (std::abs(s1 - s2) > 1e-3) {
      const Eigen::Vector2d u1 = svd.matrixU().col(0);
      CHECK((H.topLeftCorner<2, 2>() / 2.0 * u1 - w(s1) * u1).norm() <= 1e-9 * w(s1));
    }
  }
  const double angle = 0.7;
  Eigen::Matrix2d R;
  R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  CHECK((slim_proxy_hessian(R) - 8.0 * Eigen::Matrix4d::Identity()).norm() <= 1e-12);
}

TEST_CASE("per-face chain rule: jacobian_operator reproduces face_jacobian", "[sd_optimizer]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1.3, 0.1, 0.2, 0.2, 0.9, -0.3;
  const Eigen::MatrixXi F = (Eigen::MatrixXi(1, 3) << 0, 1, 2).finished();
  const RestShape rest = rest_shape(V, F);
  Eigen::MatrixX2d UV(3, 2);
  UV << u(rng), u(rng), 1 + u(rng) * 0.2, u(rng) * 0.2, u(rng) * 0.2, 1 + u(rng) * 0.2;
  Eigen::Matrix<double, 6, 1> x;
  x << UV(0, 0), UV(0, 1), UV(1, 0), UV(1, 1), UV(2, 0), UV(2, 1);
  const Eigen::Vector4d j = jacobian_operator(rest.inverse_edges[0]) * x;
  const Eigen::Matrix2d J = face_jacobian(rest, F, UV, 0);
  CHECK((j - Eigen::Map<const Eigen::Vector4d>(J.data())).norm() <= 1e-14);
  // A translation does not change J.
  CHECK((jacobian_operator(rest.inverse_edges[0]) * Eigen::Matrix<double, 6, 1>(1, 2, 1, 2, 1, 2)).norm() <= 1e-14);
}

// ---- SCAF loop -----------------------------------------------------------------------------------

TEST_CASE("free-boundary SCAF from Tutte on the example meshes", "[sd_optimizer]") {
  for (const char* name : kExampleMeshes) {
    SECTION(name) {
      const MeshData mesh = read_mesh(data_path(name));
      Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
      const double tutte = symmetric_dirichlet(mesh.V, mesh.F, UV);
      const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {});
      INFO(name << ": Tutte " << tutte << " -> " << stats.energy_after << " in " << stats.iterations
                << " iterations, " << stats.seconds << " s");
      CHECK(stats.energy_before == tutte);
      CHECK(stats.energy_after == symmetric_dirichlet(mesh.V, mesh.F, UV));
      CHECK(stats.iterations > 0);
      CHECK(static_cast<int>(stats.history.size()) == stats.iterations);
      CHECK(stats.history.back() == stats.energy_after);
      CHECK(non_increasing(stats.history, tutte));
      // Far below Tutte: SCAF removes most of the distortion above the isometric 4.
      CHECK(stats.energy_after - 4.0 < 0.5 * (tutte - 4.0));
      if (std::string(name) == "cylinder_270.obj") CHECK(stats.energy_after < 4.01);  // developable
      CHECK(stats.flips_after == 0);
      CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
    }
  }
}

TEST_CASE("each method converges on the developable cylinder", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("cylinder_270.obj"));
  const Eigen::MatrixX2d start = tutte_embedding(mesh.V, mesh.F);
  const double tutte = symmetric_dirichlet(mesh.V, mesh.F, start);
  for (SdMethod method : {SdMethod::ProjectedNewton, SdMethod::Slim, SdMethod::Hybrid}) {
    Eigen::MatrixX2d UV = start;
    SdOptions options;
    options.method = method;
    options.max_iterations = 400;
    const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options);
    INFO("method " << static_cast<int>(method) << ": " << tutte << " -> " << stats.energy_after << " in "
                   << stats.iterations << " iterations");
    CHECK(non_increasing(stats.history, tutte));
    CHECK(stats.energy_after < 4.01);
    CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
  }
}

TEST_CASE("tolerance 0 stops once a step lowers nothing, not at the iteration cap", "[sd_optimizer]") {
  // The line search accepts a step that changes nothing (rounding), whose decrease, 0, is not
  // below a tolerance of 0: before, such a run went on to max_iterations.
  const MeshData mesh = read_mesh(std::string(INJECTIVE_PARAM_TEST_DATA_DIR) + "/grid.obj");
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F), converged = UV;
  SdOptions options;
  const double at_default = minimize_symmetric_dirichlet(mesh.V, mesh.F, converged, {}, options).energy_after;
  options.relative_tolerance = 0;
  options.max_iterations = 100000;
  const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options);
  INFO(stats.iterations << " iterations");
  CHECK(stats.iterations < 1000);
  CHECK(non_increasing(stats.history, stats.energy_before));
  CHECK(stats.energy_after <= at_default);
  // Likewise Hybrid's switch at 0: SLIM hands over once a step lowers nothing (it never did).
  options.hybrid_switch = 0;
  options.relative_tolerance = SdOptions{}.relative_tolerance;
  UV = tutte_embedding(mesh.V, mesh.F);
  const StageStats hybrid = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options);
  INFO("hybrid_switch 0: " << hybrid.iterations << " iterations");
  CHECK(hybrid.iterations < 1000);
}

TEST_CASE("refined scaffold: interior scaffold vertices are unknowns too", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("saddle.obj"));
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  const double tutte = symmetric_dirichlet(mesh.V, mesh.F, UV);
  SdOptions options;
  options.scaffold.rho = 20.0;  // many interior points
  const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options);
  CHECK(stats.iterations > 0);
  CHECK(non_increasing(stats.history, tutte));
  CHECK(stats.energy_after - 4.0 < 0.5 * (tutte - 4.0));
  CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
}

TEST_CASE("fixed vertices stay bit-identical", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("saddle.obj"));
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  const Topology topology = analyze_topology(mesh.F, static_cast<int>(mesh.V.rows()));
  const std::vector<int>& loop = topology.boundary_loops.front();
  // Two boundary vertices and one interior vertex (not on the loop).
  std::vector<int> fixed = {loop[0], loop[loop.size() / 2]};
  std::vector<bool> on_loop(mesh.V.rows(), false);
  for (int v : loop) on_loop[v] = true;
  for (int v = static_cast<int>(mesh.V.rows()) / 2; v < mesh.V.rows(); ++v)
    if (!on_loop[v]) {
      fixed.push_back(v);
      break;
    }
  const Eigen::MatrixX2d before = UV;
  const double tutte = symmetric_dirichlet(mesh.V, mesh.F, UV);
  const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, fixed);
  for (int v : fixed) {
    CHECK(UV(v, 0) == before(v, 0));
    CHECK(UV(v, 1) == before(v, 1));
    CHECK(std::signbit(UV(v, 0)) == std::signbit(before(v, 0)));
  }
  CHECK(stats.iterations > 0);
  CHECK(stats.energy_after < 0.8 * tutte);
  CHECK(non_increasing(stats.history, tutte));
  CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
}

// assemble() writes H in place into hessian_pattern's layout; it must give exactly the matrix
// that setFromTriplets makes of the faces' 6×6 blocks in face order (the pull's diagonal last):
// same pattern, same bits, so that the factorizations, hence the layouts, do not change.
TEST_CASE("assemble's Hessian is setFromTriplets' of the face blocks, bit for bit", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("bumpy_square.obj"));
  const Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  const int n = static_cast<int>(mesh.V.rows());
  const Topology topology = analyze_topology(mesh.F, n);
  ScaffoldOptions refined;
  refined.rho = 20.0;  // free scaffold vertices too
  const Scaffold S = build_scaffold(UV, topology.boundary_loops.front(), {}, refined);
  const Eigen::MatrixX2d W = union_positions(UV, S);
  const Eigen::MatrixXi UF = union_faces(mesh.F, S);
  const RestShape rest = concatenate(rest_shape(mesh.V, mesh.F), rest_shape(W, S.faces));
  ConstraintMap pulled;
  pulled.emplace(n / 3, Eigen::Vector2d(0.1, -0.2));
  pulled.emplace(2 * n / 3, Eigen::Vector2d(-0.3, 0.05));

  sd_detail::Problem p;
  p.F = &UF;
  p.rest = &rest;
  p.num_mesh_faces = mesh.F.rows();
  p.mesh_area = rest.area.head(mesh.F.rows()).sum();
  p.scaffold_lambda = 0.01;
  p.pull = &pulled;
  p.pull_weight = 3.0;
  p.dof.assign(W.rows(), -1);
  std::vector<bool> fixed(W.rows(), false);
  for (int v : S.box_vertices) fixed[v] = true;
  fixed[0] = fixed[n / 2] = true;  // eliminated corners of some faces
  for (Eigen::Index v = 0; v < W.rows(); ++v)
    if (!fixed[v]) p.dof[v] = p.num_free++;
  REQUIRE(p.num_free > n);  // some scaffold vertices are unknowns

  for (const SdMethod method : {SdMethod::ProjectedNewton, SdMethod::Slim}) {
    Eigen::SparseMatrix<double> H;
    Eigen::VectorXd gradient;
    sd_detail::AssemblyScratch scratch;
    sd_detail::assemble(p, W, method, H, gradient, scratch);

    std::vector<Eigen::Triplet<double>> triplets;
    for (Eigen::Index f = 0; f < UF.rows(); ++f) {
      const Eigen::Matrix<double, 4, 6> A = jacobian_operator(rest.inverse_edges[f]);
      const Eigen::Matrix2d J = face_jacobian(rest, UF, W, f);
      const Eigen::Matrix4d K = method == SdMethod::Slim ? slim_proxy_hessian(J) : symmetric_dirichlet_hessian(J, true);
      const Eigen::Matrix<double, 6, 6> block = p.face_weight(f) * (A.transpose() * K * A);
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) {
          const int da = p.dof[UF(f, a / 2)], db = p.dof[UF(f, b / 2)];
          if (da < 0 || db < 0) continue;
          const int row = 2 * da + a % 2, col = 2 * db + b % 2;
          if (col <= row) triplets.emplace_back(row, col, block(a, b));
        }
    }
    for (const auto& [v, target] : pulled)
      for (int r = 0; r < 2; ++r) triplets.emplace_back(2 * p.dof[v] + r, 2 * p.dof[v] + r, 2 * p.pull_weight);
    Eigen::SparseMatrix<double> reference(2 * p.num_free, 2 * p.num_free);
    reference.setFromTriplets(triplets.begin(), triplets.end());

    REQUIRE(H.isCompressed());
    REQUIRE(H.nonZeros() == reference.nonZeros());
    CHECK(std::equal(H.outerIndexPtr(), H.outerIndexPtr() + H.cols() + 1, reference.outerIndexPtr()));
    CHECK(std::equal(H.innerIndexPtr(), H.innerIndexPtr() + H.nonZeros(), reference.innerIndexPtr()));
    CHECK(std::memcmp(H.valuePtr(), reference.valuePtr(), sizeof(double) * static_cast<std::size_t>(H.nonZeros())) == 0);
  }
}

TEST_CASE("reusing the factor as a CG preconditioner reaches the exact-Newton energy", "[sd_optimizer]") {
  // Four boundary vertices pinned: no rescaling, so the Newton iterations do all the work.
  const MeshData mesh = read_mesh(data_path("bumpy_square.obj"));
  const std::vector<int> loop = analyze_topology(mesh.F, static_cast<int>(mesh.V.rows())).boundary_loops.front();
  const size_t q = loop.size() / 4;
  const std::vector<int> fixed = {loop[0], loop[q], loop[2 * q], loop[3 * q]};
  const Eigen::MatrixX2d start = tutte_embedding(mesh.V, mesh.F);
  auto run = [&](int pcg_iterations, SdProfile& profile) {
    Eigen::MatrixX2d UV = start;
    SdOptions options;
    options.pcg_iterations = pcg_iterations;
    options.max_iterations = 400;  // both to convergence
    options.profile = &profile;
    const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, fixed, options);
    CHECK(stats.iterations < options.max_iterations);  // converged
    CHECK(non_increasing(stats.history, stats.energy_before));
    CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
    return stats;
  };
  SdProfile exact_profile, reused_profile;
  const StageStats exact = run(0, exact_profile);
  const StageStats reused = run(SdOptions{}.pcg_iterations, reused_profile);
  INFO("exact: " << exact.iterations << " iterations, " << exact_profile.factorizations << " factorizations, E "
                 << exact.energy_after << "; reused: " << reused.iterations << " iterations, "
                 << reused_profile.factorizations << " factorizations, E " << reused.energy_after);
  // Exact: one factorization per direction, the last perhaps rejected by the line search.
  CHECK(exact_profile.factorizations >= exact.iterations);
  CHECK(exact_profile.factorizations <= exact.iterations + 1);
  CHECK(reused_profile.factorizations < reused.iterations / 2);
  CHECK(reused.energy_after - 4.0 < 1.0005 * (exact.energy_after - 4.0));  // measured: 0.991
}

namespace {
// sphere_cap at its SD optimum, with three interior vertices sent a fifth of the layout away in
// different directions.
struct PullCase {
  MeshData mesh = read_mesh(data_path("sphere_cap.off"));
  Eigen::MatrixX2d UV;
  ConstraintMap targets;
  double diagonal = 0;
  PullCase() {
    UV = tutte_embedding(mesh.V, mesh.F);
    minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {});
    diagonal = (UV.colwise().maxCoeff() - UV.colwise().minCoeff()).norm();
    const Topology topology = analyze_topology(mesh.F, static_cast<int>(mesh.V.rows()));
    std::vector<bool> on_loop(mesh.V.rows(), false);
    for (int v : topology.boundary_loops.front()) on_loop[v] = true;
    const double angles[] = {0.3, 2.4, 4.4};
    for (int k = 0, v = 7; k < 3; v += static_cast<int>(mesh.V.rows()) / 4) {
      if (on_loop[v]) continue;
      targets[v] = UV.row(v).transpose() + 0.2 * diagonal * Eigen::Vector2d(std::cos(angles[k]), std::sin(angles[k]));
      ++k;
    }
  }
  double distance(const Eigen::MatrixX2d& X) const {
    double sum = 0;
    for (const auto& [v, t] : targets) sum += (X.row(v).transpose() - t).squaredNorm();
    return sum;
  }
};
}  // namespace

TEST_CASE("pull_to_targets and the SD optimizer refuse bad indices before using them", "[sd_optimizer]") {
  PullCase c;
  const int n = static_cast<int>(c.UV.rows());
  CHECK_THROWS_WITH(pull_to_targets(c.mesh.V, c.mesh.F, c.UV, ConstraintMap{{n, {0, 0}}}, 1.0, 1e-6),
                    Catch::Contains("pull_to_targets: vertex " + std::to_string(n) + " out of range"));
  CHECK_THROWS_WITH(pull_to_targets(c.mesh.V, c.mesh.F, c.UV, ConstraintMap{{-1, {0, 0}}}, 1.0, 1e-6),
                    Catch::Contains("vertex -1 out of range"));
  Eigen::MatrixXi F = c.mesh.F;
  F(0, 1) = n + 5;
  CHECK_THROWS_WITH(minimize_symmetric_dirichlet(c.mesh.V, F, c.UV, {}), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(minimize_symmetric_dirichlet(c.mesh.V.leftCols(2), c.mesh.F, c.UV, {}), Catch::Contains("3 columns"));
  // Values too: they returned NaN energies or 0 iterations without a word.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXd V = c.mesh.V;
  V(4, 2) = nan;
  CHECK_THROWS_WITH(minimize_symmetric_dirichlet(V, c.mesh.F, c.UV, {}), Catch::Contains("non-finite"));
  CHECK_THROWS_WITH(pull_to_targets(c.mesh.V, c.mesh.F, c.UV, ConstraintMap{{4, {nan, 1}}}, 1.0, 1e-6),
                    Catch::Contains("target of vertex 4 is not finite"));
  CHECK_THROWS_WITH(pull_to_targets(c.mesh.V, c.mesh.F, c.UV, c.targets, -5.0, 1e-6), Catch::Contains("strength"));
  CHECK_THROWS_WITH(pull_to_targets(c.mesh.V, c.mesh.F, c.UV, c.targets, 1.0, nan), Catch::Contains("tolerance"));
  // The free functions index V, UV and X by F: checked first.
  CHECK_THROWS_WITH(rest_shape(c.mesh.V, F), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(rest_shape(Eigen::MatrixX2d(c.UV), F), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(symmetric_dirichlet(c.mesh.V, c.mesh.F, Eigen::MatrixX2d(c.UV.topRows(n - 1))),
                    Catch::Contains("UV has " + std::to_string(n - 1) + " rows"));
  CHECK_THROWS_WITH(symmetric_dirichlet(c.mesh.V, Eigen::MatrixXi(0, 3), c.UV), Catch::Contains("no faces"));
  CHECK_THROWS_WITH(max_flip_free_step(F, c.UV, c.UV), Catch::Contains("out of range"));
  CHECK_THROWS_WITH(max_flip_free_step(c.mesh.F, c.UV, Eigen::MatrixX2d(c.UV.topRows(2))), Catch::Contains("D has 2 rows"));
}

TEST_CASE("pull_to_targets drags free vertices toward their targets, injective throughout", "[sd_optimizer]") {
  PullCase c;
  const double before = c.distance(c.UV);
  const StageStats stats = pull_to_targets(c.mesh.V, c.mesh.F, c.UV, c.targets, 1.0, 1e-6 * c.diagonal);
  CHECK(stats.stage == "pull");
  CHECK(stats.iterations > 0);
  CHECK(c.distance(c.UV) < 0.01 * before);
  CHECK(verify(c.mesh.V, c.mesh.F, c.UV, {}).injective);
}

// Why solve() pulls with Newton steps first: a pull re-weights its objective every iteration, so
// Hybrid's SLIM steps keep lowering it by more than hybrid_switch and Newton's turn comes late.
TEST_CASE("pull_to_targets with projected Newton steps arrives in fewer iterations than Hybrid", "[sd_optimizer]") {
  PullCase newton_case, hybrid_case;
  const double tolerance = 1e-3 * newton_case.diagonal;
  SdOptions newton, hybrid;
  newton.method = SdMethod::ProjectedNewton;
  hybrid.method = SdMethod::Hybrid;
  newton.max_iterations = hybrid.max_iterations = 1000;
  const StageStats by_newton = pull_to_targets(newton_case.mesh.V, newton_case.mesh.F, newton_case.UV,
                                               newton_case.targets, 1.0, tolerance, newton);
  const StageStats by_hybrid = pull_to_targets(hybrid_case.mesh.V, hybrid_case.mesh.F, hybrid_case.UV,
                                               hybrid_case.targets, 1.0, tolerance, hybrid);
  INFO("Newton " << by_newton.iterations << " iterations, Hybrid " << by_hybrid.iterations);
  for (const PullCase* c : {&newton_case, &hybrid_case}) {
    for (const auto& [v, t] : c->targets) CHECK((c->UV.row(v).transpose() - t).norm() <= tolerance);
    CHECK(verify(c->mesh.V, c->mesh.F, c->UV, {}).injective);
  }
  CHECK(by_newton.iterations < by_hybrid.iterations);
}

TEST_CASE("SCAF is deterministic", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("wavy_disk.ply"));
  const Eigen::MatrixX2d start = tutte_embedding(mesh.V, mesh.F);
  Eigen::MatrixX2d a = start, b = start;
  SdOptions options;
  options.max_iterations = 15;
  const StageStats sa = minimize_symmetric_dirichlet(mesh.V, mesh.F, a, {}, options);
  const StageStats sb = minimize_symmetric_dirichlet(mesh.V, mesh.F, b, {}, options);
  CHECK(sa.history == sb.history);
  CHECK(std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0);
}

TEST_CASE("expired control stops before the first iteration", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("sphere_cap.off"));
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  const Eigen::MatrixX2d before = UV;
  StageControl control;
  control.deadline = StageControl::Clock::now() - std::chrono::seconds(1);
  const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, {}, control);
  CHECK(stats.stopped_by_time);
  CHECK(stats.iterations == 0);
  CHECK(stats.history.empty());
  CHECK(UV == before);
  CHECK(stats.energy_after == stats.energy_before);
  CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
}

TEST_CASE("expires_within: work that would end past the deadline", "[sd_optimizer]") {
  StageControl control;
  CHECK(!control.expires_within(1e9));  // no deadline
  control.deadline = StageControl::Clock::now() + std::chrono::seconds(100);
  CHECK(!control.expired());
  CHECK(!control.expires_within(0));
  CHECK(!control.expires_within(50));
  CHECK(control.expires_within(200));
  control.deadline = StageControl::Clock::now() - std::chrono::seconds(1);
  CHECK(control.expires_within(0));
}

TEST_CASE("a control cancelled from another thread stops the run as a deadline does", "[sd_optimizer]") {
  std::atomic<bool> cancelled{false};
  StageControl control;
  control.cancelled = &cancelled;
  CHECK(!control.expired());
  CHECK(!control.expires_within(1e9));
  cancelled = true;
  CHECK(control.expired());
  CHECK(control.expires_within(0));
  cancelled = false;

  const MeshData mesh = read_mesh(data_path("bumpy_square.obj"));
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  const double tutte = symmetric_dirichlet(mesh.V, mesh.F, UV);
  SdOptions options;
  options.relative_tolerance = 0;  // would run to max_iterations without the cancel
  options.max_iterations = 100000;
  StageStats stats;
  std::thread run([&] { stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options, control); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  cancelled = true;
  run.join();
  CHECK(stats.stopped_by_time);
  CHECK(stats.iterations < options.max_iterations);
  CHECK(stats.energy_after <= tutte);
  CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
}

TEST_CASE("a deadline mid-run keeps the best injective layout", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("bumpy_square.obj"));
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  const double tutte = symmetric_dirichlet(mesh.V, mesh.F, UV);
  StageControl control;
  control.deadline = StageControl::Clock::now() + std::chrono::milliseconds(30);
  SdOptions options;
  options.relative_tolerance = 0;  // would run to max_iterations without the deadline
  options.max_iterations = 100000;
  const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options, control);
  CHECK(stats.stopped_by_time);
  CHECK(stats.energy_after <= tutte);
  CHECK(non_increasing(stats.history, tutte));
  CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
}

TEST_CASE("a run's first iteration goes by the last iteration of the run before", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("bumpy_square.obj"));
  const Eigen::MatrixX2d tutte = tutte_embedding(mesh.V, mesh.F);
  Eigen::MatrixX2d UV = tutte;
  StageControl control;
  const StageStats first = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, {}, control);
  REQUIRE(first.iterations > 1);
  CHECK(control.step_seconds > 0);  // left for the next run
  CHECK(control.step_seconds < first.seconds);

  // A deadline a minute away, and a last iteration said to have taken two: nothing starts.
  control.deadline = StageControl::Clock::now() + std::chrono::seconds(60);
  control.step_seconds = 120;
  UV = tutte;
  const StageStats second = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, {}, control);
  CHECK(second.stopped_by_time);
  CHECK(second.iterations == 0);
  CHECK(verify(mesh.V, mesh.F, UV, {}).injective);
}

TEST_CASE("progress never goes back and reaches 1 when the tolerance stops the descent", "[sd_optimizer]") {
  const MeshData mesh = read_mesh(data_path("bumpy_square.obj"));
  Eigen::MatrixX2d UV = tutte_embedding(mesh.V, mesh.F);
  std::vector<double> fractions;
  StageControl control;
  control.progress = [&](const std::string& stage, double fraction) {
    CHECK(stage == "sd_optimizer");
    fractions.push_back(fraction);
  };
  SdOptions options;  // the default cap (1000) is far above what this run needs
  const StageStats stats = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, {}, options, control);
  REQUIRE(stats.iterations > 1);
  REQUIRE(stats.iterations < options.max_iterations);
  REQUIRE(fractions.size() == static_cast<std::size_t>(stats.iterations));
  for (std::size_t k = 0; k < fractions.size(); ++k) {
    INFO("report " << k);
    CHECK(fractions[k] >= 0);
    CHECK(fractions[k] <= 1);
    if (k > 0) CHECK(fractions[k] >= fractions[k - 1]);
    if (k + 1 < fractions.size()) CHECK(fractions[k] < 1);  // done only when it is
  }
  CHECK(fractions.back() == 1.0);  // the step that stopped it lowered the energy by less than the tolerance
  // Before it, iterations alone would have said at most a few percent.
  CHECK(fractions[fractions.size() - 2] > 0.5);
}

// ---- benchmark (hidden: run with "[.sd_bench]") -------------------------------------------------------
// For each mesh and method: the default run (iterations, time, per-phase breakdown), then a run
// without the tolerance stop, timed per iteration, to compare the time each method needs to get
// within 1% and 0.01% of the lowest energy gap reached (E - E*) / (E0 - E*).

TEST_CASE("benchmark: projected Newton vs SLIM", "[.sd_bench]") {
  auto run = [](const std::string& label, const MeshData& mesh, int pn_cap, int slim_cap,
                const std::vector<int>& fixed = {}) {
    const Eigen::MatrixX2d start = tutte_embedding(mesh.V, mesh.F);
    std::vector<std::vector<std::pair<double, double>>> traces;  // (seconds, energy) per method
    double best = std::numeric_limits<double>::infinity(), e0 = 0;
    const char* names[] = {"PN", "SLIM", "HYB"};
    for (SdMethod method : {SdMethod::ProjectedNewton, SdMethod::Slim, SdMethod::Hybrid}) {
      const char* name = names[static_cast<int>(method)];
      Eigen::MatrixX2d UV = start;
      SdProfile profile;
      SdOptions options;
      options.method = method;
      options.profile = &profile;
      const StageStats s = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, fixed, options);
      const int it = std::max(1, s.iterations);
      std::printf("%-18s %-4s n=%6d default: it=%3d E %.6f -> %.6f  %.3fs = %.2fms/it (scaffold %.2f, "
                  "assembly %.2f, solve %.2f, line search %.2f) injective=%d\n",
                  label.c_str(), name, static_cast<int>(mesh.V.rows()), s.iterations, s.energy_before,
                  s.energy_after, s.seconds, 1e3 * s.seconds / it, 1e3 * profile.scaffold / it,
                  1e3 * profile.assembly / it, 1e3 * profile.solve / it, 1e3 * profile.line_search / it,
                  verify(mesh.V, mesh.F, UV, {}).injective ? 1 : 0);
      // Untoleranced run, timestamped through the progress callback.
      UV = start;
      options.profile = nullptr;
      options.relative_tolerance = 0;
      options.max_iterations = method == SdMethod::ProjectedNewton ? pn_cap : slim_cap;
      std::vector<std::pair<double, double>> trace;
      const auto t0 = StageControl::Clock::now();
      StageControl control;
      control.progress = [&](const std::string&, double) { trace.emplace_back(seconds_since(t0), 0.0); };
      const StageStats r = minimize_symmetric_dirichlet(mesh.V, mesh.F, UV, fixed, options, control);
      for (size_t k = 0; k < trace.size(); ++k) trace[k].second = r.history[k];
      e0 = r.energy_before;
      if (!trace.empty()) best = std::min(best, trace.back().second);
      traces.push_back(trace);
    }
    for (int m = 0; m < 3; ++m) {
      std::printf("%-18s %-4s to gap", label.c_str(), names[m]);
      for (double gap : {1e-2, 1e-4}) {
        int k = 0;
        while (k < static_cast<int>(traces[m].size()) && traces[m][k].second - best > gap * (e0 - best)) ++k;
        if (k < static_cast<int>(traces[m].size()))
          std::printf("  %g: %3d it %.3fs", gap, k + 1, traces[m][k].first);
        else
          std::printf("  %g: not reached in %zu it", gap, traces[m].size());
      }
      std::printf("   (E* = %.8f)\n", best);
    }
  };
  for (const char* name : kExampleMeshes) run(name, read_mesh(data_path(name)), 60, 200);
  // Constrained: four boundary vertices pinned where Tutte put them (no rescaling possible).
  const MeshData bumpy = read_mesh(data_path("bumpy_square.obj"));
  const std::vector<int> loop = analyze_topology(bumpy.F, static_cast<int>(bumpy.V.rows())).boundary_loops.front();
  const size_t q = loop.size() / 4;
  run("bumpy 4 fixed", bumpy, 60, 200, {loop[0], loop[q], loop[2 * q], loop[3 * q]});
  run("generated 224x224", generated_disk(224, 224), 20, 30);
}

TEST_CASE("rest_shape refuses a 2-column MatrixXd instead of reading it as 3D", "[sd_optimizer]") {
  Eigen::MatrixXd V2(3, 2);
  V2 << 0, 0, 1, 0, 0, 1;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 2;
  REQUIRE_THROWS_WITH(rest_shape(V2, F), Catch::Contains("3 columns"));
  const Eigen::MatrixX2d X = V2;
  CHECK(rest_shape(X, F).area(0) == Approx(0.5));
}
