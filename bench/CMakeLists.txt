# The benchmark's corpus builder (ip-corpus) and, with tests on, the smoke run of the suite.
add_executable(ip-corpus corpus_tool.cpp)
target_link_libraries(ip-corpus PRIVATE injective_param OpenMeshTools)
target_compile_options(ip-corpus PRIVATE ${INJECTIVE_PARAM_WARNINGS})

# Runs one command and reports its peak RSS (Python cannot: see the comment in peak_rss.cpp).
add_executable(ip-peak-rss peak_rss.cpp)
target_compile_options(ip-peak-rss PRIVATE ${INJECTIVE_PARAM_WARNINGS})

# ctest runs the smoke subset of the benchmark (bench/README.md): it builds the smoke corpus into
# this build directory (CGAL's data meshes from libcgal-demo, downloaded with `apt-get download`
# when the package is not installed) and fails unless every case is certified by the checker,
# except the ones listed in known_failures.txt (which must still fail: the list stays exact).
if(INJECTIVE_PARAM_BUILD_TESTS AND TARGET injective-param)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME bench_smoke
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run.py --subset smoke --build-corpus
        --corpus-dir ${CMAKE_CURRENT_BINARY_DIR}/corpus --out ${CMAKE_CURRENT_BINARY_DIR}/results
        --run-name smoke --time-limit 60 --corpus-jobs 1
        --cli $<TARGET_FILE:injective-param> --ip-corpus $<TARGET_FILE:ip-corpus>
        --rss-helper $<TARGET_FILE:ip-peak-rss>
        --known-failures ${CMAKE_CURRENT_SOURCE_DIR}/known_failures.txt)
  else()
    add_test(NAME bench_smoke COMMAND sh -c
      "echo 'bench_smoke: python3 not found; install it (scripts/install-deps.sh does)' >&2; exit 1")
  endif()
  set_tests_properties(bench_smoke PROPERTIES TIMEOUT 900 LABELS bench)
  # The runner's summary arithmetic (comparison with the previous run, quantiles, the 100k target).
  if(Python3_Interpreter_FOUND)
    add_test(NAME bench_runner COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_test.py)
  endif()
  add_test(NAME ip_corpus
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/corpus_tool_test.sh $<TARGET_FILE:ip-corpus> ${PROJECT_SOURCE_DIR}
      $<TARGET_FILE:injective-param>)
endif()
