find_package(Catch2 2 REQUIRED)
include(${Catch2_DIR}/Catch.cmake)

# Catch2's main, compiled once for every test executable.
add_library(catch_main OBJECT main.cpp)
target_link_libraries(catch_main PUBLIC Catch2::Catch2)

# One executable per pipeline module, so that each step is built and tested on its own.
function(injective_param_test name)
  add_executable(test_${name} test_${name}.cpp $<TARGET_OBJECTS:catch_main>)
  target_link_libraries(test_${name} PRIVATE injective_param Catch2::Catch2)
  target_compile_options(test_${name} PRIVATE ${INJECTIVE_PARAM_WARNINGS})
  target_compile_definitions(test_${name} PRIVATE
    INJECTIVE_PARAM_DATA_DIR="${PROJECT_SOURCE_DIR}/examples/data"
    INJECTIVE_PARAM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  catch_discover_tests(test_${name} TEST_PREFIX "${name}: ")
endfunction()

# The foundation modules also build into one executable, injective_param_tests.
add_executable(injective_param_tests test_mesh.cpp test_io.cpp test_verify.cpp test_init.cpp
  test_headers.cpp test_sparse_cholesky.cpp $<TARGET_OBJECTS:catch_main>)
target_link_libraries(injective_param_tests PRIVATE injective_param Catch2::Catch2)
target_compile_options(injective_param_tests PRIVATE ${INJECTIVE_PARAM_WARNINGS})
target_compile_definitions(injective_param_tests PRIVATE
  INJECTIVE_PARAM_DATA_DIR="${PROJECT_SOURCE_DIR}/examples/data"
  INJECTIVE_PARAM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
catch_discover_tests(injective_param_tests)

foreach(module IN ITEMS similarity_fit scaffold sd_optimizer flip_removal remesh pull_path solve)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${module}.cpp)
    injective_param_test(${module})
  endif()
endforeach()

add_test(NAME consumer_project_builds_against_install
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DMESH=${PROJECT_SOURCE_DIR}/examples/data/saddle.obj
    -DCONSTRAINTS=${PROJECT_SOURCE_DIR}/examples/data/saddle.constraints
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)

if(INJECTIVE_PARAM_BUILD_CLI)
  add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh
    $<TARGET_FILE:injective-param> ${PROJECT_SOURCE_DIR})
endif()
