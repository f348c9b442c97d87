// Users who include the umbrella header must not pay CGAL's compile time, nor need CHOLMOD's
// headers (CHOLMOD is linked through the library, see detail/sparse_cholesky.hpp).
#include <injective_param/injective_param.hpp>

#if defined(CGAL_VERSION) || defined(CGAL_VERSION_NR)
#error "injective_param.hpp pulls in CGAL"
#endif
#if defined(CHOLMOD_MAIN_VERSION) || defined(EIGEN_CHOLMODSUPPORT_MODULE_H)
#error "injective_param.hpp pulls in CHOLMOD"
#endif

#include <catch2/catch.hpp>

TEST_CASE("the umbrella header compiles without CGAL or CHOLMOD", "[headers]") {
  SUCCEED("compiled test_headers.cpp without CGAL or CHOLMOD macros");
}
