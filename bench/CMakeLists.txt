# The benchmark's corpus builder (ip-corpus) and, with tests on, the smoke run of the suite.
add_executable(ip-corpus corpus_tool.cpp)
target_link_libraries(ip-corpus PRIVATE injective_param OpenMeshTools)
target_compile_options(ip-corpus PRIVATE ${INJECTIVE_PARAM_WARNINGS})
