# Installs the built project into a fresh prefix, then configures, builds and runs
# examples/consumer against it: what a user of find_package(injective_param) does.
# The consumer is built three times: with the default flags, with -march=native and with
# AddressSanitizer, flags that change how Eigen allocates and aligns. A matrix the library
# allocates and the program frees (Result::uv) must meet one allocator on both sides, and the
# program's own vectorized code the alignment it assumes (EIGEN_MAX_ALIGN_BYTES and
# EIGEN_MALLOC_ALREADY_ALIGNED in CMakeLists.txt).
# Arguments: -DBUILD_DIR= -DSOURCE_DIR= -DWORK_DIR= -DMESH= -DCONSTRAINTS=
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}")
  endif()
endfunction()

run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix")
set(flags_default "")
set(flags_native "-march=native")
set(flags_asan "-fsanitize=address -fno-omit-frame-pointer")
foreach(variant IN ITEMS default native asan)
  set(flags "${flags_${variant}}")
  message("consumer built with: '${flags}'")
  run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/examples/consumer" -B "${WORK_DIR}/build-${variant}"
      -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS=${flags}"
      "-DCMAKE_EXE_LINKER_FLAGS=${flags}")
  run(${CMAKE_COMMAND} --build "${WORK_DIR}/build-${variant}" -j2)
  # Leaks are not what this checks (and would name other libraries' one-time allocations).
  run(${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
      "${WORK_DIR}/build-${variant}/consumer" "${MESH}" "${CONSTRAINTS}")
endforeach()
