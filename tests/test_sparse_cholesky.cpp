// detail::SparseCholesky, the CHOLMOD factorization shared by init, flip removal and the SD
// optimizer: solves, reports (never hides) a matrix that is not positive definite, reuses its
// symbolic analysis while the pattern stays, and gives the same bits on every run.
#include <injective_param/detail/sparse_cholesky.hpp>
#include <injective_param/process_settings.hpp>

#include <catch2/catch.hpp>

#include <Eigen/Cholesky>

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

using injective_param::detail::SparseCholesky;

namespace {

// Graph Laplacian of an n×n grid plus `diagonal`·I: positive definite for diagonal > 0.
Eigen::SparseMatrix<double> grid_laplacian(int n, double diagonal, bool lower_only) {
  std::vector<Eigen::Triplet<double>> t;
  auto id = [n](int i, int j) { return j * n + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      t.emplace_back(id(i, j), id(i, j), diagonal);
      for (auto [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (i + di >= n || j + dj >= n) continue;
        const int a = id(i, j), b = id(i + di, j + dj);
        t.emplace_back(a, a, 1.0);
        t.emplace_back(b, b, 1.0);
        t.emplace_back(std::max(a, b), std::min(a, b), -1.0);
        if (!lower_only) t.emplace_back(std::min(a, b), std::max(a, b), -1.0);
      }
    }
  Eigen::SparseMatrix<double> A(n * n, n * n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

}  // namespace

TEST_CASE("SparseCholesky solves a positive definite system, lower triangle or full", "[sparse_cholesky]") {
  const Eigen::SparseMatrix<double> full = grid_laplacian(12, 0.1, false);
  const Eigen::SparseMatrix<double> lower = grid_laplacian(12, 0.1, true);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(full.rows(), 2);
  const Eigen::MatrixXd expected = Eigen::MatrixXd(full).llt().solve(B);
  for (const auto* A : {&full, &lower}) {
    SparseCholesky cholesky;
    REQUIRE(cholesky.factorize(*A));
    REQUIRE(cholesky.ok());
    const Eigen::MatrixXd X = cholesky.solve(B);
    CHECK((X - expected).norm() <= 1e-10 * expected.norm());
    const Eigen::VectorXd x = cholesky.solve(B.col(0));  // a vector right-hand side
    CHECK((x - expected.col(0)).norm() <= 1e-10 * expected.norm());
  }
}

TEST_CASE("SparseCholesky on a large grid has a small residual and the same bits twice",
          "[sparse_cholesky]") {
  const Eigen::SparseMatrix<double> A = grid_laplacian(150, 1e-3, true);
  const Eigen::SparseMatrix<double> full = A.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 2.0);
  // Both modes, whichever side of the default bound this grid falls.
  for (const double supernodal_above : {std::numeric_limits<double>::infinity(), 0.0}) {
    SparseCholesky first(supernodal_above), second(supernodal_above);
    REQUIRE(first.factorize(A));
    REQUIRE(second.factorize(A));
    CHECK(first.supernodal() == (supernodal_above == 0.0));
    const Eigen::VectorXd x = first.solve(b);
    CHECK((full * x - b).norm() <= 1e-9 * b.norm());
    CHECK(x == second.solve(b));
  }
}

TEST_CASE("SparseCholesky reports a matrix that is not positive definite; a shift can fix it",
          "[sparse_cholesky]") {
  Eigen::SparseMatrix<double> A = grid_laplacian(6, 0.0, true);  // singular: constants
  for (const double d : {0.0, -0.5}) {  // singular, then indefinite
    Eigen::SparseMatrix<double> M = A;
    M.diagonal().array() += d;
    SparseCholesky cholesky;
    CHECK_FALSE(cholesky.factorize(M));
    CHECK_FALSE(cholesky.ok());
    CHECK_THROWS_AS(cholesky.solve(Eigen::VectorXd::Ones(M.rows())), std::logic_error);
    // Same matrix, shifted into positive definiteness: the failed factor is reusable.
    REQUIRE(cholesky.factorize(M, 1.0));
    const Eigen::VectorXd b = Eigen::VectorXd::Ones(M.rows());
    const Eigen::MatrixXd shifted = Eigen::MatrixXd(Eigen::SparseMatrix<double>(M.selfadjointView<Eigen::Lower>())) +
                                    Eigen::MatrixXd::Identity(M.rows(), M.rows());
    CHECK((shifted * cholesky.solve(b) - b).norm() <= 1e-10);
  }
  Eigen::SparseMatrix<double> nan = grid_laplacian(4, 1.0, true);
  nan.coeffRef(5, 5) = std::numeric_limits<double>::quiet_NaN();
  SparseCholesky cholesky;
  CHECK_FALSE(cholesky.factorize(nan));
}

TEST_CASE("SparseCholesky analyses a pattern once and again only when it changes", "[sparse_cholesky]") {
  SparseCholesky cholesky;
  const Eigen::SparseMatrix<double> A = grid_laplacian(10, 0.5, true);
  REQUIRE(cholesky.factorize(A));
  Eigen::SparseMatrix<double> B = A;
  B.coeffs() *= 2.0;  // same pattern, other values
  REQUIRE(cholesky.factorize(B));
  CHECK(cholesky.analyses() == 1);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(B.rows());
  const Eigen::SparseMatrix<double> B_full = B.selfadjointView<Eigen::Lower>();
  CHECK((B_full * cholesky.solve(b) - b).norm() <= 1e-10);
  REQUIRE(cholesky.factorize(grid_laplacian(11, 0.5, true)));  // other pattern
  CHECK(cholesky.analyses() == 2);
  CHECK(cholesky.solve(Eigen::VectorXd::Ones(121)).size() == 121);
  CHECK_THROWS_AS(cholesky.solve(b), std::invalid_argument);  // 100 rows for a 121×121 matrix
}

TEST_CASE("SparseCholesky: an empty system, a non-square matrix", "[sparse_cholesky]") {
  SparseCholesky cholesky;
  CHECK(cholesky.factorize(Eigen::SparseMatrix<double>(0, 0)));
  CHECK(cholesky.solve(Eigen::MatrixXd(0, 2)).cols() == 2);
  CHECK_THROWS_AS(cholesky.factorize(Eigen::SparseMatrix<double>(3, 2)), std::invalid_argument);
}

TEST_CASE("SparseCholesky: a given nested-dissection order solves the same system with less fill",
          "[sparse_cholesky]") {
  const int n = 200;  // large enough for nested dissection's lower fill to show
  const Eigen::SparseMatrix<double> A = grid_laplacian(n, 0.1, true);
  const std::vector<int> order = SparseCholesky::nested_dissection(A);
  REQUIRE(order.size() == static_cast<std::size_t>(n * n));
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> identity(n * n);
  std::iota(identity.begin(), identity.end(), 0);
  REQUIRE(sorted == identity);  // a permutation

  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n * n, -1.0, 2.0);
  SparseCholesky natural_choice, given;
  REQUIRE(natural_choice.factorize(A));
  REQUIRE(given.factorize(A, 0.0, &order));
  const Eigen::VectorXd x = given.solve(b);
  const Eigen::SparseMatrix<double> full = grid_laplacian(n, 0.1, false);
  CHECK((full * x - b).norm() <= 1e-10 * b.norm());
  CHECK((x - natural_choice.solve(b)).norm() <= 1e-10 * x.norm());
  CHECK(given.flops() > 0);
  CHECK(given.flops() <= natural_choice.flops());  // nested dissection beats AMD on a grid

  // The same pattern and order reuse the analysis; another order redoes it.
  REQUIRE(given.factorize(A, 1.0, &order));
  CHECK(given.analyses() == 1);
  std::vector<int> reversed(order.rbegin(), order.rend());
  REQUIRE(given.factorize(A, 0.0, &reversed));
  CHECK(given.analyses() == 2);
  CHECK((full * given.solve(b) - b).norm() <= 1e-10 * b.norm());

  std::vector<int> short_order(order.begin(), order.end() - 1);
  CHECK_THROWS_AS(given.factorize(A, 0.0, &short_order), std::invalid_argument);
}

TEST_CASE("SparseCholesky goes supernodal above its flop bound: same solution, same refusals",
          "[sparse_cholesky]") {
  const Eigen::SparseMatrix<double> A = grid_laplacian(40, 1e-2, true);
  const Eigen::SparseMatrix<double> full = grid_laplacian(40, 1e-2, false);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 2.0);
  const std::vector<int> order = SparseCholesky::nested_dissection(A);
  SparseCholesky simplicial, supernodal(0.0);  // every factorization counts more than 0 flops
  for (const std::vector<int>* given : {static_cast<const std::vector<int>*>(nullptr), &order}) {
    REQUIRE(simplicial.factorize(A, 0.0, given));
    REQUIRE(supernodal.factorize(A, 0.0, given));
    CHECK_FALSE(simplicial.supernodal());
    CHECK(supernodal.supernodal());
    const Eigen::VectorXd x = supernodal.solve(b);
    CHECK((full * x - b).norm() <= 1e-10 * b.norm());
    CHECK((x - simplicial.solve(b)).norm() <= 1e-10 * x.norm());
    CHECK(supernodal.flops() == simplicial.flops());  // the same order again, so the same fill
  }
  CHECK(supernodal.analyses() == 2);

  // Not positive definite (singular, then indefinite), or a NaN: refused, then a shift is accepted.
  // Singular exactly, whatever the BLAS's rounding: row and column 800 are empty, so that pivot is 0.
  Eigen::SparseMatrix<double> singular = A;
  singular.prune([](Eigen::Index i, Eigen::Index j, double) { return i != 800 && j != 800; });
  Eigen::SparseMatrix<double> indefinite = A;
  indefinite.diagonal().array() -= 0.5;
  for (const Eigen::SparseMatrix<double>* M : {&singular, &indefinite}) {
    SparseCholesky cholesky(0.0);
    CHECK_FALSE(cholesky.factorize(*M));
    CHECK_FALSE(cholesky.ok());
    REQUIRE(cholesky.factorize(*M, 1.0));
    CHECK(cholesky.supernodal());
  }
  for (const int at : {0, 800, 1599}) {  // three columns, so NaNs in several supernodes
    Eigen::SparseMatrix<double> nan = A;
    nan.coeffRef(at, at) = std::numeric_limits<double>::quiet_NaN();
    SparseCholesky cholesky(0.0);
    CHECK_FALSE(cholesky.factorize(nan));
  }
}

// A SCAF run's patterns change a little at a time; each new one is analysed in the mode the last
// one chose, and again in the other only when its flops say so. The bits must not depend on that
// history: a factor analysed straight in supernodal mode solves exactly as one analysed first in
// simplicial mode (a fresh object).
TEST_CASE("SparseCholesky analyses a new pattern in the last mode first, with the same bits, and switches modes",
          "[sparse_cholesky]") {
  const Eigen::SparseMatrix<double> big = grid_laplacian(40, 1e-2, true);
  const Eigen::SparseMatrix<double> small = grid_laplacian(10, 1e-2, true);
  Eigen::SparseMatrix<double> coupled = big;  // a long-range coupling, like the scaffold's
  coupled.coeffRef(1599, 0) = -0.01;
  coupled.coeffRef(0, 0) += 0.01;
  coupled.coeffRef(1599, 1599) += 0.01;
  coupled.makeCompressed();
  SparseCholesky probe;
  REQUIRE(probe.factorize(small));
  const double small_flops = probe.flops();
  REQUIRE(probe.factorize(big));
  const double bound = std::sqrt(small_flops * probe.flops());  // small below it, big above
  REQUIRE(small_flops < bound);

  SparseCholesky cholesky(bound);
  auto solves = [&](const Eigen::SparseMatrix<double>& lower) {
    const Eigen::SparseMatrix<double> full = lower.selfadjointView<Eigen::Lower>();
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(lower.rows(), -1.0, 2.0);
    return (full * cholesky.solve(b) - b).norm() <= 1e-10 * b.norm();
  };
  REQUIRE(cholesky.factorize(big));
  CHECK(cholesky.supernodal());
  CHECK(solves(big));
  REQUIRE(cholesky.factorize(coupled));  // analysed straight in supernodal mode
  CHECK(cholesky.supernodal());
  CHECK(solves(coupled));
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(coupled.rows(), -1.0, 2.0);
  auto same_bits = [&](SparseCholesky& other) {
    const Eigen::VectorXd x = cholesky.solve(b), y = other.solve(b);
    return std::memcmp(x.data(), y.data(), sizeof(double) * static_cast<std::size_t>(x.size())) == 0;
  };
  SparseCholesky fresh(bound);
  REQUIRE(fresh.factorize(coupled));
  CHECK(same_bits(fresh));
  // The same with a given elimination order, as the SD optimizer factors.
  const std::vector<int> order = SparseCholesky::nested_dissection(coupled);
  REQUIRE(cholesky.factorize(big, 0.0, &order));
  REQUIRE(cholesky.supernodal());
  REQUIRE(cholesky.factorize(coupled, 0.0, &order));
  SparseCholesky fresh_ordered(bound);
  REQUIRE(fresh_ordered.factorize(coupled, 0.0, &order));
  CHECK(same_bits(fresh_ordered));
  REQUIRE(cholesky.factorize(small));  // below the bound: back to simplicial
  CHECK_FALSE(cholesky.supernodal());
  CHECK(solves(small));
  REQUIRE(cholesky.factorize(big));
  CHECK(cholesky.supernodal());
  CHECK(solves(big));
  CHECK(cholesky.analyses() == 6);
}

// CHOLMOD 3's supernodal factorization asks OpenMP for a compile-time 4 threads, far too many on
// a 2-core machine (see src/sparse_cholesky.cpp); factorize() makes the calling thread's parallel
// regions inactive and then gives back the caller's own OpenMP settings. An OpenMP runtime keeps the threads of its
// first team alive, so "one thread" shows as the process having started no other.
TEST_CASE("SparseCholesky's supernodal factorization starts no OpenMP thread and restores the caller's settings",
          "[sparse_cholesky]") {
  const auto get_dynamic = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_dynamic"));
  const auto get_max_threads = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
  const auto set_dynamic = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_dynamic"));
  const auto set_num_threads = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
  const auto get_levels = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
  const auto set_levels = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
  if (!get_dynamic || !get_max_threads || !set_dynamic || !set_num_threads || !get_levels || !set_levels) {
    WARN("no OpenMP runtime loaded (CHOLMOD built without OpenMP): nothing to check");
    return;
  }
  auto threads = [] {
    std::size_t count = 0;
    for ([[maybe_unused]] const auto& task : std::filesystem::directory_iterator("/proc/self/task")) ++count;
    return count;
  };
  const std::size_t before = threads();  // more than 1 with a threaded OpenBLAS's pool
  const int dynamic = get_dynamic(), max_threads = get_max_threads(), levels = get_levels();
  set_dynamic(0);
  set_num_threads(3);
  set_levels(2);
  // CHOLMOD's loops go parallel from a few hundred unknowns: 3600 here.
  const Eigen::SparseMatrix<double> A = grid_laplacian(60, 1e-2, true);
  SparseCholesky cholesky(0.0);
  REQUIRE(cholesky.factorize(A));
  REQUIRE(cholesky.supernodal());
  const std::size_t after = threads();  // before the solve: an OpenMP OpenBLAS's solve may start some
  CHECK(get_dynamic() == 0);
  CHECK(get_max_threads() == 3);
  CHECK(get_levels() == 2);
  set_dynamic(dynamic);
  set_num_threads(max_threads);
  set_levels(levels);
  if (before > 1) {
    WARN(before << " threads before the factorization (a threaded BLAS?): the thread count proves nothing");
  } else {
    CHECK(after == 1);
  }
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 2.0);
  CHECK((grid_laplacian(60, 1e-2, false) * cholesky.solve(b) - b).norm() <= 1e-10 * b.norm());
}

TEST_CASE("apply_process_settings runs a threaded OpenBLAS on one thread", "[sparse_cholesky]") {
  const auto get_threads = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  const auto set_threads = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (!get_threads || !set_threads) {
    WARN("the BLAS is not OpenBLAS: nothing to check");
    return;
  }
  set_threads(2);
  const bool threaded = get_threads() == 2;  // OpenBLAS's serial build has one, whatever it is told
  injective_param::apply_process_settings();
  CHECK(get_threads() == 1);
  if (!threaded) WARN("OpenBLAS's serial build: it had one thread already");
}

TEST_CASE("SparseCholesky used from two threads at once gives the bits it gives alone", "[sparse_cholesky]") {
  // solve() runs attempts at once when concurrent_use_is_safe(): each thread's orderings,
  // factors (supernodal, on the BLAS, and simplicial) and solutions must be what one thread
  // alone makes. Two threads ordering at once got other orderings before METIS was serialized.
  if (!SparseCholesky::concurrent_use_is_safe()) {
    WARN("this BLAS (OpenBLAS's serial build) is not safe to call from two threads: solve() runs one attempt at a time");
    return;
  }
  const Eigen::SparseMatrix<double> A = grid_laplacian(90, 1e-3, true);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 2.0);
  struct Run {
    std::vector<int> order;
    Eigen::VectorXd supernodal, simplicial;
  };
  auto run = [&] {
    Run r;
    r.order = SparseCholesky::nested_dissection(A);
    SparseCholesky super(0.0), simple(std::numeric_limits<double>::infinity());
    if (super.factorize(A, 0.0, &r.order)) r.supernodal = super.solve(b);
    if (simple.factorize(A)) r.simplicial = simple.solve(b);
    return r;
  };
  const Run alone = run();
  REQUIRE(alone.supernodal.size() == A.rows());
  REQUIRE(alone.simplicial.size() == A.rows());
  constexpr int repeats = 12;
  std::vector<Run> runs(2 * repeats);
  {
    std::thread other([&] {
      for (int k = 0; k < repeats; ++k) runs[2 * k + 1] = run();
    });
    for (int k = 0; k < repeats; ++k) runs[2 * k] = run();
    other.join();
  }
  int different = 0;
  for (const Run& r : runs)
    different += r.order != alone.order || r.supernodal != alone.supernodal || r.simplicial != alone.simplicial;
  CHECK(different == 0);
}
