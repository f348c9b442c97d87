// CHOLMOD behind detail::SparseCholesky (see include/injective_param/detail/sparse_cholesky.hpp):
// the only file that includes cholmod.h.
#include <injective_param/detail/sparse_cholesky.hpp>

#include <Eigen/CholmodSupport>

#include <algorithm>
#include <cmath>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace injective_param::detail {

struct SparseCholesky::Impl {
  Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower> cholmod;
  std::vector<int> outer, inner;  // pattern of the last analysed matrix
  bool analysed = false;
  bool factored = false;  // the last factorize() succeeded
  Eigen::Index size = 0;
  int analyses = 0;

  Impl() {
    // Simplicial LLᵀ (see the header for why not supernodal): no BLAS call, no OpenMP region.
    cholmod.setMode(Eigen::CholmodSimplicialLLt);
    // A matrix that is not positive definite is an outcome the callers handle (shift, fallback,
    // "no descent"), not something to print on the user's stderr.
    cholmod.cholmod().print = 0;
  }

  // Negative CHOLMOD statuses are errors (not the "not positive definite" warning).
  void throw_on_error(const char* what) const {
    const int status = const_cast<Impl*>(this)->cholmod.cholmod().status;
    if (status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    if (status < CHOLMOD_OK)
      throw std::runtime_error(std::string("CHOLMOD ") + what + " failed with status " + std::to_string(status));
  }

  bool same_pattern(const Eigen::SparseMatrix<double>& A) const {
    const Eigen::Index cols = A.cols(), nnz = A.nonZeros();
    return analysed && size == cols && static_cast<Eigen::Index>(outer.size()) == cols + 1 &&
           static_cast<Eigen::Index>(inner.size()) == nnz &&
           std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
           std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
  }
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

bool SparseCholesky::factorize(const Eigen::SparseMatrix<double>& matrix, double shift) {
  if (matrix.rows() != matrix.cols())
    throw std::invalid_argument("SparseCholesky: the matrix is " + std::to_string(matrix.rows()) + "×" +
                                std::to_string(matrix.cols()) + ", not square");
  Impl& d = *impl_;
  d.factored = false;
  if (matrix.cols() == 0) {  // nothing to factor; CHOLMOD is not asked about an empty matrix
    d.analysed = false;
    d.size = 0;
    d.factored = true;
    return true;
  }
  Eigen::SparseMatrix<double> compressed;
  const Eigen::SparseMatrix<double>* A = &matrix;
  if (!matrix.isCompressed()) {
    compressed = matrix;
    compressed.makeCompressed();
    A = &compressed;
  }
  if (!d.same_pattern(*A)) {
    d.analysed = false;
    d.cholmod.analyzePattern(*A);
    d.throw_on_error("analysis");
    d.outer.assign(A->outerIndexPtr(), A->outerIndexPtr() + A->cols() + 1);
    d.inner.assign(A->innerIndexPtr(), A->innerIndexPtr() + A->nonZeros());
    d.size = A->cols();
    d.analysed = true;
    ++d.analyses;
  }
  d.cholmod.setShift(shift);
  d.cholmod.factorize(*A);
  d.throw_on_error("factorization");
  // CHOLMOD stops at a pivot <= 0 but lets a NaN pivot through (NaN <= 0 is false): a NaN or
  // infinite entry anywhere in row i of L reaches L(i,i), so a finite log-determinant (the sum of
  // log L(i,i)) certifies the whole factor.
  d.factored = d.cholmod.info() == Eigen::Success && std::isfinite(d.cholmod.logDeterminant());
  return d.factored;
}

bool SparseCholesky::ok() const { return impl_->factored; }

Eigen::MatrixXd SparseCholesky::solve(const Eigen::Ref<const Eigen::MatrixXd>& B) const {
  const Impl& d = *impl_;
  if (!d.factored) throw std::logic_error("SparseCholesky::solve without a successful factorize()");
  if (B.rows() != d.size)
    throw std::invalid_argument("SparseCholesky::solve: right-hand side has " + std::to_string(B.rows()) +
                                " rows, the matrix " + std::to_string(d.size));
  if (d.size == 0) return Eigen::MatrixXd(0, B.cols());
  Eigen::MatrixXd X = d.cholmod.solve(B);
  d.throw_on_error("solve");
  if (d.cholmod.info() != Eigen::Success) throw std::runtime_error("CHOLMOD solve failed");
  return X;
}

int SparseCholesky::analyses() const { return impl_->analyses; }

}  // namespace injective_param::detail
