// injective_param/detail/sparse_cholesky.hpp — the library's one sparse Cholesky solver (CHOLMOD).
// Internal: used by the uniform-weight Tutte solve (init.hpp; mean-value weights are not
// symmetric: SparseLU), flip removal's global step (flip_removal.hpp) and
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
//                          supernodal_above_flops (constructor; 1e8 by default, see below).
//   cholesky.flops()       floating-point operations of one factorization, as last analysed
//                          (the fill's; a supernodal factor also multiplies some explicit zeros).
//   SparseCholesky::concurrent_use_is_safe()   whether two threads may factor and solve at once,
//                          each with its own SparseCholesky: false with OpenBLAS's serial build,
//                          whose buffers are shared (orderings are made one at a time whatever the
//                          BLAS: METIS's random generator is process-wide).
//   SparseCholesky::use_blas_threads(count)   a threaded OpenBLAS, the one CHOLMOD calls, runs on
//                          `count` threads from now on, for the whole process (one:
//                          apply_process_settings, process_settings.hpp, says why); any other BLAS
//                          is left alone.
//   perm = SparseCholesky::nested_dissection(P)   a fill-reducing elimination order for the
//                          symmetric pattern P (lower triangle read): CHOLMOD's nested dissection
//                          (METIS bisection, constrained minimum degree on the parts). Costs a few
//                          analyses, but on 2D meshes its fill grows far slower than AMD's: at
//                          144k unknowns it halves the factorization time.
//
// Why CHOLMOD: its simplicial numeric factorization is as fast as Eigen's SimplicialLLT
// (measured at 36k and 144k unknowns: within 5%), but it takes a given elimination order and has
// nested dissection, which at 144k unknowns halves the factorization's cost against AMD.
// Why simplicial, and supernodal above 1e8 flops: the supernodal factorization works on dense
// column blocks through BLAS, which pays only once the blocks are large. One factorization of a
// 2-unknowns-per-vertex grid system in nested-dissection order, simplicial against supernodal
// (one OpenMP thread, the supernode sizes of src/sparse_cholesky.cpp, Debian's serial OpenBLAS):
// 2.5k vertices (1.6e7 flops) 0.007 s against 0.005, 8.1k (9.8e7) 0.038 against 0.019, 26k
// (5.8e8) 0.194 against 0.072. End to end, scaling L2 (4.6k vertices, simplicial at 1e8) took
// 1.78 s, and 1.71 and 1.75 s with the bound at 3e7 and 1e7 (supernodal): there the solves
// dominate; L3 (18k) 11.9 s with 1e9 and 8.3 s with 1e8. The bound stays at 1e8 (meshes from
// 5–10k vertices on, with their scaffold: in the corpus fandisk-patch1's 4.7k went supernodal,
// lion-head's 8.4k did not) because a supernodal factor's bits depend on the BLAS and the CPU
// (below). The earlier bound, 1e9, dated from when CHOLMOD's OpenMP loops ran 4 threads on 2
// cores; under it, with the reference BLAS, supernodal was slower up to 72k vertices (not
// re-measured since).
// Why LLᵀ rather than LDLᵀ: LLᵀ fails on any pivot <= 0, so "factorize succeeded" means
// "positive definite" (an LDLᵀ accepts negative pivots and fails only on zero ones).
// Why compiled (src/sparse_cholesky.cpp, behind a pointer): cholmod.h stays out of every public
// header, as CGAL does; users link CHOLMOD through the injective_param target but never compile
// against it.
//
// Determinism: the ordering (AMD, METIS or nested dissection, seeded deterministically) depends
// only on the pattern. The simplicial factorization and solves are CHOLMOD's own sequential loops
// (no BLAS, no OpenMP): their bits depend neither on the thread count nor on the BLAS installed. A
// supernodal factor's bits depend on the BLAS library, on the CPU (OpenBLAS picks its kernels at
// run time), and on the BLAS's thread count if it is a threaded build (scripts/install-deps.sh
// installs OpenBLAS's pthread build; use_blas_threads(1), which apply_process_settings() calls,
// sets it to one thread). CHOLMOD's own OpenMP loops (the supernodal factorization's only; they
// write each entry once, so their bits never depended on the thread count) run on one thread: the
// calling thread's max-active-levels is 0 (every parallel region a team of one) and its
// nthreads-var 1 for the call, then restored; see src/sparse_cholesky.cpp for why and what it
// measured.

#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>
#include <vector>

namespace injective_param::detail {

class SparseCholesky {
 public:
  explicit SparseCholesky(double supernodal_above_flops = 1e8);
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
  static bool concurrent_use_is_safe();
  static void use_blas_threads(int count);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace injective_param::detail
