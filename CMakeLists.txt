cmake_minimum_required(VERSION 3.16)
project(injective_param VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INJECTIVE_PARAM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(INJECTIVE_PARAM_BUILD_CLI "Build the injective-param command-line tool" ON)
option(INJECTIVE_PARAM_BUILD_EXAMPLES "Build the example programs" ON)
option(INJECTIVE_PARAM_BUILD_BENCH "Build the benchmark corpus builder (bench/)" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# CONFIG: CGAL ships a FindOpenMesh.cmake that would shadow OpenMesh's own config.
find_package(OpenMesh CONFIG REQUIRED)
find_package(CGAL REQUIRED)
find_package(Threads REQUIRED)  # solve() runs its attempts on threads (Options::threads)
include(cmake/injective_param_cholmod.cmake)
if(NOT INJECTIVE_PARAM_CHOLMOD_FOUND)
  message(FATAL_ERROR "${INJECTIVE_PARAM_CHOLMOD_MESSAGE}")
endif()

add_library(injective_param STATIC
  src/io.cpp
  src/mesh.cpp
  src/process_settings.cpp
  src/pull_path.cpp
  src/report.cpp
  src/scaffold.cpp
  src/solve.cpp
  src/sparse_cholesky.cpp
  src/remesh.cpp
  src/verify.cpp
)
add_library(injective_param::injective_param ALIAS injective_param)
set_target_properties(injective_param PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  EXPORT_NAME injective_param)
target_compile_features(injective_param PUBLIC cxx_std_17)
target_include_directories(injective_param PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen picks its heap allocator and the alignment of its types from the flags a file is compiled
# with (-mavx2, -march=native, -fsanitize=address), and the library's matrices are freed by the
# caller's code (Result::uv) and the other way round: a program built with other flags than the
# library freed memory with the wrong allocator (a crash in ~Result). So both sides use Eigen's
# own aligned allocator, whose free() works whatever alignment the allocating side asked for
# (plain malloc cannot give the 32 or 64 bytes AVX code expects of it), and the same 16-byte
# alignment of fixed-size types, so that structures holding them have one layout.
target_compile_definitions(injective_param PUBLIC _USE_MATH_DEFINES EIGEN_MAX_ALIGN_BYTES=16
  EIGEN_MALLOC_ALREADY_ALIGNED=0)
# CGAL and CHOLMOD stay out of the public headers; they are link-only dependencies of the static
# library (exported as $<LINK_ONLY:...>: consumers link them, never compile against them).
target_link_libraries(injective_param
  PUBLIC Eigen3::Eigen OpenMeshCore
  PRIVATE CGAL::CGAL injective_param::cholmod Threads::Threads ${CMAKE_DL_LIBS})  # dlsym: src/sparse_cholesky.cpp
# OpenMesh's VectorT default constructor leaves its storage uninitialized by design, which GCC 12
# reports from every property push_back; the noise would hide our own warnings.
set(INJECTIVE_PARAM_WARNINGS -Wall -Wextra -Wno-maybe-uninitialized)
target_compile_options(injective_param PRIVATE ${INJECTIVE_PARAM_WARNINGS})

if(INJECTIVE_PARAM_BUILD_CLI)
  add_executable(injective-param src/cli/main.cpp)
  target_link_libraries(injective-param PRIVATE injective_param)
  target_compile_options(injective-param PRIVATE ${INJECTIVE_PARAM_WARNINGS})
endif()

# ---- install + package config ----
install(DIRECTORY include/injective_param DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES docs/defaults.md DESTINATION ${CMAKE_INSTALL_DOCDIR})  # the headers point to it
install(TARGETS injective_param EXPORT injective_paramTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(INJECTIVE_PARAM_BUILD_CLI)
  install(TARGETS injective-param RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
set(INJECTIVE_PARAM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/injective_param)
install(EXPORT injective_paramTargets
  NAMESPACE injective_param::
  DESTINATION ${INJECTIVE_PARAM_CMAKE_DIR})
configure_package_config_file(cmake/injective_paramConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/injective_paramConfig.cmake
  INSTALL_DESTINATION ${INJECTIVE_PARAM_CMAKE_DIR})
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/injective_paramConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/injective_paramConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/injective_paramConfigVersion.cmake
  cmake/injective_param_cholmod.cmake
  DESTINATION ${INJECTIVE_PARAM_CMAKE_DIR})

if(INJECTIVE_PARAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(INJECTIVE_PARAM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(INJECTIVE_PARAM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
