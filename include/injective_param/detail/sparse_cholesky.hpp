// injective_param/detail/sparse_cholesky.hpp — the library's one sparse Cholesky solver (CHOLMOD).
// Internal: used by the Tutte solve (init.hpp), flip removal's global step (flip_removal.hpp) and
// the SD optimizer's Newton/SLIM step (sd_optimizer.hpp); not part of the public interface.
//
//   SparseCholesky cholesky;
//   bool ok = cholesky.factorize(A, shift)   numeric factorization of A + shift·I for a symmetric
//                          A of which only the lower triangle is read (a full A works as well).
//                          The symbolic analysis (fill-reducing ordering, elimination tree) is redone
//                          only when A's pattern differs from the last analysed one: the SD
//                          optimizer's Hessian keeps its pattern while the scaffold's
//                          connectivity does.
//                          false when A + shift·I is not numerically positive definite (a pivot
//                          <= 0 or NaN) or CHOLMOD fails; then ok() is false and solve() throws.
//   X = cholesky.solve(B)  (A + shift·I)⁻¹ B for a dense B with any number of columns.
//   cholesky.analyses()    how many symbolic analyses were done (for tests and profiling).
//
// Why CHOLMOD, and why simplicial: on the SD optimizer's 100k-unknown Hessians (50k-vertex
// mesh) CHOLMOD's symbolic analysis takes ~0.05 s where Eigen's SimplicialLDLT takes ~0.3 s, and
// the optimizer re-analyses whenever the scaffold's connectivity changes, which early on is every
// iteration; its simplicial numeric factorization is as fast as Eigen's (~0.45 s, 1.1 GFlop).
// CHOLMOD's supernodal LLᵀ was slower here (0.5–1.4 s): with Debian's reference BLAS the dense
// kernels gain nothing on 2D-mesh supernodes, and its OpenMP loops oversubscribe a busy machine.
// Why LLᵀ rather than LDLᵀ: LLᵀ fails on any pivot <= 0, so "factorize succeeded" means
// "positive definite" (an LDLᵀ accepts negative pivots and fails only on zero ones).
// Why compiled (src/sparse_cholesky.cpp, behind a pointer): cholmod.h stays out of every public
// header, as CGAL does; users link CHOLMOD through the injective_param target but never compile
// against it.
//
// Determinism: the ordering (AMD, or METIS when CHOLMOD finds AMD's fill poor) depends only on
// the pattern, and the simplicial factorization and solves are CHOLMOD's own sequential loops (no
// BLAS, no OpenMP), so the bits depend neither on the thread count nor on the BLAS installed.

#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>

namespace injective_param::detail {

class SparseCholesky {
 public:
  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;
  SparseCholesky(const SparseCholesky&) = delete;  // a CHOLMOD factor has one owner
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  bool factorize(const Eigen::SparseMatrix<double>& A, double shift = 0.0);
  bool ok() const;
  Eigen::MatrixXd solve(const Eigen::Ref<const Eigen::MatrixXd>& B) const;
  int analyses() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace injective_param::detail
