// CHOLMOD behind detail::SparseCholesky (see include/injective_param/detail/sparse_cholesky.hpp):
// the only file that includes cholmod.h.
#include <injective_param/detail/sparse_cholesky.hpp>

#include <Eigen/CholmodSupport>

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace injective_param::detail {

namespace {

// One CHOLMOD workspace, configured for LLᵀ, simplicial unless a factorization is large (see the
// header for why).
struct Common {
  cholmod_common c;
  Common() {
    cholmod_start(&c);
    c.supernodal = CHOLMOD_SIMPLICIAL;
    c.final_ll = 1;    // keep L as LLᵀ, so a factor exists only for a positive definite matrix
    c.final_asis = 0;
    // A matrix that is not positive definite is an outcome the callers handle (shift, fallback,
    // "no descent"), not something to print on the user's stderr.
    c.print = 0;
    // Relaxed amalgamation up to 3 times CHOLMOD's default sizes (nrelax: supernodes of up to 4,
    // 16, 48 columns merge when their explicit zeros are any fraction, < 0.8, < 0.1 of the
    // entries; read by the supernodal analysis only): fewer, larger dense blocks, so larger BLAS
    // calls and fewer OpenMP regions (each costs futex and sysinfo calls even on one thread). One
    // supernodal factorization of a 2-unknowns-per-vertex grid system (73k vertices) in
    // nested-dissection order, best of 6, at 146k unknowns: default 0.354 s; ×2 0.271 s, ×3
    // 0.242 s, ×4 0.229 s, with the factor's storage +15%, +32%, +47% (the explicit zeros; flops()
    // does not count their work). Raising zrelax (the tolerated fractions) as well gained nothing.
    c.nrelax[0] = 12, c.nrelax[1] = 48, c.nrelax[2] = 144;
  }
  ~Common() { cholmod_finish(&c); }
  Common(const Common&) = delete;
  Common& operator=(const Common&) = delete;

  // Negative CHOLMOD statuses are errors (not the "not positive definite" warning).
  void throw_on_error(const char* what) const {
    if (c.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    if (c.status < CHOLMOD_OK)
      throw std::runtime_error(std::string("CHOLMOD ") + what + " failed with status " + std::to_string(c.status));
  }
};

// Where to look up the libraries CHOLMOD runs on (its OpenMP runtime, its BLAS): a handle on the
// loaded libcholmod searches it and its dependencies, so this works also when the program was
// loaded with dlopen(RTLD_LOCAL), where RTLD_DEFAULT sees none of them.
void* cholmod_scope() {
  static void* const scope = [] {
    Dl_info info;
    if (dladdr(reinterpret_cast<void*>(&cholmod_factorize_p), &info) && info.dli_fname)
      if (void* cholmod = dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD)) return cholmod;  // kept open
    return RTLD_DEFAULT;
  }();
  return scope;
}

// Runs CHOLMOD's OpenMP loops on one thread while it lives. CHOLMOD 3's supernodal factorization
// asks for num_threads(CHOLMOD_OMP_NUM_THREADS), fixed at 4 when it was compiled, in thousands of
// small parallel regions per factorization; OMP_NUM_THREADS cannot lower it. With 4 threads on 2
// cores, scaling L4 (72k vertices) took 69 s, 17 of them in the kernel (2 million context
// switches); with OMP_THREAD_LIMIT=1, 50 s; with 2 threads, 48 s: the threads buy nothing worth a
// thread count that depends on the machine. The bits were the same all three ways.
// max-active-levels-var = 0 makes every parallel region inactive, a team of the calling thread
// alone, decided before the runtime looks at anything else. It is a per-task setting since
// OpenMP 5.0 (checked with Debian 12's libgomp, GCC 12: another thread still reads the old
// value), saved and restored here, so neither the caller's other OpenMP regions nor other
// threads see a change. The earlier guard, dyn-var true and nthreads-var 1, made libgomp consult
// the load average at every region: 4.8 µs a region against 1.4 for an inactive one, and scaling
// L4 took 46.7 s against 42.8 (L3 8.74 s against 8.44), with the same bits. What is left is
// libgomp's team barrier, a futex syscall per region (about 12k regions per factorization at 18k
// vertices). nthreads-var is set to 1 as well, for an OpenMP
// build of OpenBLAS: it sizes its work by omp_get_max_threads(), and its level-3 work items wait
// for each other, so planned for two threads and run in an inactive region by one they could
// never finish; with 1 the factorization's BLAS calls run on one thread (the solve's do not).
// The runtime is the one CHOLMOD itself is linked with, found through CHOLMOD's own library
// handle and dlsym rather than linked here: the library then depends on no particular OpenMP
// runtime, and the guard does nothing when CHOLMOD has none.
class OneOpenMPThread {
 public:
  // Inactive for a simplicial factorization, which has no OpenMP loops: the caller's thread
  // settings are then not even touched.
  explicit OneOpenMPThread(bool active) {
    const Runtime& omp = runtime();
    if (!active || !omp.available()) return;
    omp_ = &omp;
    saved_levels_ = omp.get_max_active_levels();
    saved_threads_ = omp.get_max_threads();
    omp.set_max_active_levels(0);
    omp.set_num_threads(1);
  }
  ~OneOpenMPThread() {
    if (!omp_) return;
    omp_->set_num_threads(saved_threads_);
    omp_->set_max_active_levels(saved_levels_);
  }
  OneOpenMPThread(const OneOpenMPThread&) = delete;
  OneOpenMPThread& operator=(const OneOpenMPThread&) = delete;

 private:
  struct Runtime {
    int (*get_max_active_levels)() = nullptr;
    void (*set_max_active_levels)(int) = nullptr;
    int (*get_max_threads)() = nullptr;
    void (*set_num_threads)(int) = nullptr;
    bool available() const { return get_max_active_levels && set_max_active_levels && get_max_threads && set_num_threads; }
  };
  static const Runtime& runtime() {
    static const Runtime found = [] {
      void* scope = cholmod_scope();
      Runtime r;
      r.get_max_active_levels = reinterpret_cast<int (*)()>(dlsym(scope, "omp_get_max_active_levels"));
      r.set_max_active_levels = reinterpret_cast<void (*)(int)>(dlsym(scope, "omp_set_max_active_levels"));
      r.get_max_threads = reinterpret_cast<int (*)()>(dlsym(scope, "omp_get_max_threads"));
      r.set_num_threads = reinterpret_cast<void (*)(int)>(dlsym(scope, "omp_set_num_threads"));
      return r;
    }();
    return found;
  }
  const Runtime* omp_ = nullptr;  // set while the caller's settings are held
  int saved_levels_ = 1;
  int saved_threads_ = 1;
};

// METIS draws from one process-wide random number generator, reseeded at each call: two calls at
// once interleave its draws, and each gets another ordering than it would alone (seen in a
// stress test: two threads, 70 of 80 orderings of a 14k-vertex grid differed). Every call that
// may reach METIS holds this lock, so that an ordering depends on the pattern alone.
std::mutex& metis_lock() {
  static std::mutex lock;
  return lock;
}

// The lower triangle of a compressed symmetric matrix, as CHOLMOD sees it (no copy).
cholmod_sparse lower_view(const Eigen::SparseMatrix<double>& A) {
  cholmod_sparse view = Eigen::viewAsCholmod(A);
  view.stype = -1;
  return view;
}

}  // namespace

struct SparseCholesky::Impl {
  explicit Impl(double supernodal_above) : supernodal_above(supernodal_above) {}
  Common common;
  double supernodal_above;        // flops above which the factor is supernodal
  cholmod_factor* factor = nullptr;
  std::vector<int> outer, inner;  // pattern of the last analysed matrix
  std::vector<int> ordering;      // the ordering it was analysed with (empty: CHOLMOD's choice)
  bool factored = false;          // the last factorize() succeeded
  Eigen::Index size = 0;
  int analyses = 0;
  double flops = 0;               // of the last analysed factorization

  ~Impl() { release(); }
  void release() {
    if (factor) cholmod_free_factor(&factor, &common.c);
    factor = nullptr;
  }

  bool same_analysis(const Eigen::SparseMatrix<double>& A, const std::vector<int>* given) const {
    const Eigen::Index cols = A.cols(), nnz = A.nonZeros();
    const bool same_ordering = given ? *given == ordering : ordering.empty();
    return factor && same_ordering && size == cols && static_cast<Eigen::Index>(outer.size()) == cols + 1 &&
           static_cast<Eigen::Index>(inner.size()) == nnz &&
           std::equal(outer.begin(), outer.end(), A.outerIndexPtr()) &&
           std::equal(inner.begin(), inner.end(), A.innerIndexPtr());
  }
};

SparseCholesky::SparseCholesky(double supernodal_above_flops)
    : impl_(std::make_unique<Impl>(supernodal_above_flops)) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

bool SparseCholesky::factorize(const Eigen::SparseMatrix<double>& matrix, double shift,
                               const std::vector<int>* ordering) {
  if (matrix.rows() != matrix.cols())
    throw std::invalid_argument("SparseCholesky: the matrix is " + std::to_string(matrix.rows()) + "×" +
                                std::to_string(matrix.cols()) + ", not square");
  if (ordering && static_cast<Eigen::Index>(ordering->size()) != matrix.cols())
    throw std::invalid_argument("SparseCholesky: an ordering of " + std::to_string(ordering->size()) +
                                " columns for a matrix of " + std::to_string(matrix.cols()));
  Impl& d = *impl_;
  d.factored = false;
  if (matrix.cols() == 0) {  // nothing to factor; CHOLMOD is not asked about an empty matrix
    d.release();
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
  cholmod_sparse view = lower_view(*A);
  cholmod_common& c = d.common.c;
  if (!d.same_analysis(*A, ordering)) {
    // One symbolic analysis, in the elimination order `perm` (CHOLMOD's choice when null: AMD,
    // and METIS when AMD's fill is poor), for a simplicial or a supernodal factor.
    auto analyze = [&](std::vector<int>* perm, int mode) {
      d.release();
      c.supernodal = mode;
      if (perm) {
        c.nmethods = 1;
        c.method[0].ordering = CHOLMOD_GIVEN;
        c.postorder = 1;
        d.factor = cholmod_analyze_p(&view, perm->data(), nullptr, 0, &c);
      } else {
        c.nmethods = 0;
        const std::lock_guard<std::mutex> metis(metis_lock());  // AMD, or METIS when AMD's fill is poor
        d.factor = cholmod_analyze(&view, &c);
      }
      c.supernodal = CHOLMOD_SIMPLICIAL;
      d.common.throw_on_error("analysis");
      if (!d.factor) throw std::runtime_error("CHOLMOD analysis returned no factor");
    };
    // The flops that decide the mode are known only after an analysis, so analyse in the mode
    // of the factor being replaced (a SCAF run's patterns change a little at a time: nearly always
    // the right one) and again only when the flops say otherwise.
    std::vector<int> perm;  // CHOLMOD is not const-correct
    auto analyze_in_given_order = [&](int mode) {
      perm = ordering ? *ordering : std::vector<int>{};
      analyze(ordering ? &perm : nullptr, mode);
    };
    analyze_in_given_order(d.factor && d.factor->is_super ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL);
    const bool supernodal = c.fl > d.supernodal_above;
    if (supernodal && !d.factor->is_super) {
      // The same elimination order again (the simplicial analysis's final, postordered one),
      // analysed for the supernodal factorization: no new ordering is computed.
      const auto* final_order = static_cast<const int*>(d.factor->Perm);
      perm.assign(final_order, final_order + d.factor->n);
      analyze(&perm, CHOLMOD_SUPERNODAL);
    } else if (!supernodal && d.factor->is_super) {
      analyze_in_given_order(CHOLMOD_SIMPLICIAL);
    }
    d.flops = c.fl;
    d.outer.assign(A->outerIndexPtr(), A->outerIndexPtr() + A->cols() + 1);
    d.inner.assign(A->innerIndexPtr(), A->innerIndexPtr() + A->nonZeros());
    d.ordering = ordering ? *ordering : std::vector<int>{};
    d.size = A->cols();
    ++d.analyses;
  }
  double beta[2] = {shift, 0.0};
  {
    const OneOpenMPThread one_thread(d.factor->is_super);
    cholmod_factorize_p(&view, beta, nullptr, 0, d.factor, &c);
  }
  d.common.throw_on_error("factorization");
  if (c.status != CHOLMOD_OK || d.factor->minor != d.factor->n) return false;
  // CHOLMOD stops at a pivot <= 0 but lets a NaN pivot through (NaN <= 0 is false): a NaN or
  // infinite entry anywhere in row i of L reaches L(i,i), so finite positive diagonal entries
  // certify the whole factor.
  const auto* x = static_cast<const double*>(d.factor->x);
  auto positive = [](double pivot) { return std::isfinite(pivot) && pivot > 0; };
  if (d.factor->is_super) {
    // Supernode s holds columns super[s] .. super[s+1]-1 as one dense column-major block of
    // pi[s+1] - pi[s] rows starting at px[s], its own columns' rows first.
    const auto* super = static_cast<const int*>(d.factor->super);
    const auto* pi = static_cast<const int*>(d.factor->pi);
    const auto* px = static_cast<const int*>(d.factor->px);
    for (std::size_t s = 0; s < d.factor->nsuper; ++s) {
      const int rows = pi[s + 1] - pi[s];
      for (int k = 0; k < super[s + 1] - super[s]; ++k)
        if (!positive(x[px[s] + static_cast<std::ptrdiff_t>(k) * rows + k])) return false;
    }
  } else {
    const auto* p = static_cast<const int*>(d.factor->p);  // each column starts with its diagonal
    for (std::size_t j = 0; j < d.factor->n; ++j)
      if (!positive(x[p[j]])) return false;
  }
  d.factored = true;
  return true;
}

bool SparseCholesky::ok() const { return impl_->factored; }

Eigen::MatrixXd SparseCholesky::solve(const Eigen::Ref<const Eigen::MatrixXd>& B) const {
  const Impl& d = *impl_;
  if (!d.factored) throw std::logic_error("SparseCholesky::solve without a successful factorize()");
  if (B.rows() != d.size)
    throw std::invalid_argument("SparseCholesky::solve: right-hand side has " + std::to_string(B.rows()) +
                                " rows, the matrix " + std::to_string(d.size));
  if (d.size == 0) return Eigen::MatrixXd(0, B.cols());
  Eigen::MatrixXd rhs = B;
  cholmod_dense b = Eigen::viewAsCholmod(rhs);
  cholmod_common& c = const_cast<Impl&>(d).common.c;
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, d.factor, &b, &c);
  d.common.throw_on_error("solve");
  if (!x) throw std::runtime_error("CHOLMOD solve failed");
  Eigen::MatrixXd X = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(x->x), B.rows(), B.cols());
  cholmod_free_dense(&x, &c);
  return X;
}

int SparseCholesky::analyses() const { return impl_->analyses; }
bool SparseCholesky::supernodal() const { return impl_->factor && impl_->factor->is_super; }
double SparseCholesky::flops() const { return impl_->flops; }

std::vector<int> SparseCholesky::nested_dissection(const Eigen::SparseMatrix<double>& pattern) {
  const Eigen::Index n = pattern.cols();
  if (pattern.rows() != n)
    throw std::invalid_argument("SparseCholesky::nested_dissection: the pattern is not square");
  std::vector<int> perm(n);
  if (n == 0) return perm;
  Eigen::SparseMatrix<double> compressed = pattern;
  compressed.makeCompressed();
  cholmod_sparse view = lower_view(compressed);
  Common common;
  std::vector<int> parent(n), member(n);
  const std::lock_guard<std::mutex> metis(metis_lock());
  cholmod_nested_dissection(&view, nullptr, 0, perm.data(), parent.data(), member.data(), &common.c);
  common.throw_on_error("nested dissection");
  return perm;
}

bool SparseCholesky::concurrent_use_is_safe() {
  // OpenBLAS's serial build may share its work buffers between threads (Debian's: with two
  // threads factoring at once, 69 of 80 solutions of the same system came out different; with
  // its pthread build, none). It is the one build whose
  // openblas_get_parallel() is 0; other BLAS libraries have no such function.
  static const bool safe = [] {
    using GetParallel = int (*)();
    const auto get_parallel = reinterpret_cast<GetParallel>(dlsym(cholmod_scope(), "openblas_get_parallel"));
    return !get_parallel || get_parallel() != 0;
  }();
  return safe;
}

void SparseCholesky::use_blas_threads(int count) {
  // Looked up where CHOLMOD finds its BLAS, so that it is the OpenBLAS CHOLMOD calls.
  using SetThreads = void (*)(int);
  if (const auto set_threads = reinterpret_cast<SetThreads>(dlsym(cholmod_scope(), "openblas_set_num_threads")))
    set_threads(count);
}

}  // namespace injective_param::detail
