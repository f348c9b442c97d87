#include <injective_param/process_settings.hpp>

#include <injective_param/detail/sparse_cholesky.hpp>

#include <climits>
#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace injective_param {

void apply_process_settings() {
#ifdef __GLIBC__
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
  mallopt(M_ARENA_MAX, 1);
#endif
  detail::SparseCholesky::use_blas_threads(1);
}

}  // namespace injective_param
