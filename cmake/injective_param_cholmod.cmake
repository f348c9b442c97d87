# Defines the imported target injective_param::cholmod: CHOLMOD (SuiteSparse), the sparse Cholesky
# behind src/sparse_cholesky.cpp. Included by the top-level CMakeLists.txt and by the installed
# package config, so that the library's build and its consumers find the same thing.
# Debian 12's SuiteSparse 5 (libsuitesparse-dev) ships neither a CMake config nor a pkg-config
# file: the header and the libraries are looked up directly. The shared libcholmod carries its own
# dependencies (METIS, LAPACK, BLAS); AMD, COLAMD, CAMD, CCOLAMD and SuiteSparse_config are listed
# too so that a static libcholmod links as well.
# Sets INJECTIVE_PARAM_CHOLMOD_FOUND; never fails by itself (the caller decides how to report).
if(TARGET injective_param::cholmod)
  set(INJECTIVE_PARAM_CHOLMOD_FOUND TRUE)
  return()
endif()
set(INJECTIVE_PARAM_CHOLMOD_FOUND FALSE)
find_path(INJECTIVE_PARAM_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(INJECTIVE_PARAM_CHOLMOD_LIBRARY cholmod)
set(_injective_param_cholmod_deps)
set(_injective_param_cholmod_missing)
foreach(_lib amd colamd camd ccolamd suitesparseconfig)
  find_library(INJECTIVE_PARAM_${_lib}_LIBRARY ${_lib})
  if(INJECTIVE_PARAM_${_lib}_LIBRARY)
    list(APPEND _injective_param_cholmod_deps ${INJECTIVE_PARAM_${_lib}_LIBRARY})
  else()
    list(APPEND _injective_param_cholmod_missing lib${_lib})
  endif()
endforeach()
mark_as_advanced(INJECTIVE_PARAM_CHOLMOD_INCLUDE_DIR INJECTIVE_PARAM_CHOLMOD_LIBRARY)
if(INJECTIVE_PARAM_CHOLMOD_INCLUDE_DIR AND INJECTIVE_PARAM_CHOLMOD_LIBRARY AND NOT _injective_param_cholmod_missing)
  add_library(injective_param::cholmod UNKNOWN IMPORTED)
  set_target_properties(injective_param::cholmod PROPERTIES
    IMPORTED_LOCATION "${INJECTIVE_PARAM_CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${INJECTIVE_PARAM_CHOLMOD_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${_injective_param_cholmod_deps}")
  set(INJECTIVE_PARAM_CHOLMOD_FOUND TRUE)
else()
  string(CONCAT INJECTIVE_PARAM_CHOLMOD_MESSAGE
    "CHOLMOD not found (cholmod.h: ${INJECTIVE_PARAM_CHOLMOD_INCLUDE_DIR}, libcholmod: "
    "${INJECTIVE_PARAM_CHOLMOD_LIBRARY}, missing: ${_injective_param_cholmod_missing}); on Debian: "
    "apt-get install libsuitesparse-dev")
endif()
unset(_injective_param_cholmod_deps)
unset(_injective_param_cholmod_missing)
