find_package(benchmark REQUIRED)
add_executable(psp_bench bench_main.cpp)
target_link_libraries(psp_bench PRIVATE psp psp_nn benchmark::benchmark_main ${PSP_OPENBLAS_RPATH})
set_target_properties(psp_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
