// injective_param/detail/sparse_cholesky.hpp — the library's one sparse Cholesky solver (CHOLMOD).
// Internal: used by the Tutte solve (init.hpp), flip removal's global step (flip_removal.hpp) and
// the SD optimizer's Newton/SLIM step (sd_optimizer.hpp); not part of the public interface.
//
//   SparseCholesky cholesky;
//   bool ok = cholesky.factorize(A, shift, ordering)   numeric factorization of A + shift·I for a
//                          symmetric A of which only the lower triangle is read (a full A works as
//                          well). The symbolic analysis (fill-reducing ordering, elimination tree) is
//                          redone only when A's pattern or the ordering differs from the last
//                          analysed ones: the SD optimizer's Hessian keeps its pattern while the
//                          scaffold's connectivity does.
//                          ordering: nullptr = CHOLMOD's choice (AMD, or METIS when AMD's fill is
//                          poor); else the elimination order to use (a permutation of the columns),
//                          so that one ordering computed once can serve matrices whose pattern
//                          changes a little (see nested_dissection).
//                          false when A + shift·I is not numerically positive definite (a pivot
//                          <= 0 or NaN) or CHOLMOD fails; then ok() is false and solve() throws.
//   X = cholesky.solve(B)  (A + shift·I)⁻¹ B for a dense B with any number of columns.
//   cholesky.analyses()    how many symbolic analyses were done (for tests and profiling).
//   cholesky.supernodal()  the current factor is supernodal: its analysis counted more than
//                          supernodal_above_flops (constructor; 1e9 by default, see below).
//   cholesky.flops()       floating-point operations of one factorization, as last analysed.
//   perm = SparseCholesky::nested_dissection(P)   a fill-reducing elimination order for the
//                          symmetric pattern P (lower triangle read): CHOLMOD's nested dissection
//                          (METIS bisection, constrained minimum degree on the parts). Costs a few
//                          analyses, but on 2D meshes its fill grows far slower than AMD's: at
//                          144k unknowns it halves the factorization time.
//
// Why CHOLMOD: its simplicial numeric factorization is as fast as Eigen's SimplicialLLT
// (measured at 36k and 144k unknowns: within 5%), but it takes a given elimination order and has
// nested dissection, which at 144k unknowns halves the factorization's cost against AMD.
// Why simplicial, and supernodal above 1e9 flops: the supernodal factorization works on dense
// column blocks through BLAS, which pays only once the blocks are large. Measured with the SD
// optimizer's pattern in nested-dissection order (2 unknowns per vertex), simplicial against
// supernodal with Debian's serial OpenBLAS: 26k vertices (2.5e8 flops) 0.10 s against 0.15 s,
// 38k (4.4e8) 0.17 against 0.23, 72k (2.2e9) 0.87 against 0.62, 288k (1.9e10) 12.0 against 2.7.
// With the reference BLAS, supernodal is slower up to 72k (1.03 s) and gains less at 288k (7.4 s).
// Why LLᵀ rather than LDLᵀ: LLᵀ fails on any pivot <= 0, so "factorize succeeded" means
// "positive definite" (an LDLᵀ accepts negative pivots and fails only on zero ones).
// Why compiled (src/sparse_cholesky.cpp, behind a pointer): cholmod.h stays out of every public
// header, as CGAL does; users link CHOLMOD through the injective_param target but never compile
// against it.
//
// Determinism: the ordering (AMD, METIS or nested dissection, seeded deterministically) depends
// only on the pattern. The simplicial factorization and solves are CHOLMOD's own sequential
// loops (no BLAS, no OpenMP): their bits depend neither on the thread count nor on the BLAS
// installed. A supernodal factor's bits depend on the BLAS library, on the CPU (OpenBLAS picks
// its kernels at run time), and on the BLAS's thread count if it is a threaded build
// (scripts/install-deps.sh installs OpenBLAS's serial build; the CLI sets a threaded OpenBLAS to
// one thread, see src/cli/main.cpp). CHOLMOD's own OpenMP loops (the supernodal factorization's
// only; they write each entry once, so their bits never depended on the thread count) run on one
// thread: with libgomp, the calling thread's OpenMP settings are held for the call and restored;
// see src/sparse_cholesky.cpp for why and what it measured.

#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>
#include <vector>

namespace injective_param::detail {

class SparseCholesky {
 public:
  explicit SparseCholesky(double supernodal_above_flops = 1e9);
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;
  SparseCholesky(const SparseCholesky&) = delete;  // a CHOLMOD factor has one owner
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  bool factorize(const Eigen::SparseMatrix<double>& A, double shift = 0.0,
                 const std::vector<int>* ordering = nullptr);
  bool ok() const;
  Eigen::MatrixXd solve(const Eigen::Ref<const Eigen::MatrixXd>& B) const;
  int analyses() const;
  bool supernodal() const;
  double flops() const;
  static std::vector<int> nested_dissection(const Eigen::SparseMatrix<double>& pattern);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace injective_param::detail
