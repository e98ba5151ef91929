find_package(benchmark REQUIRED)
add_executable(vhgrasp_bench segment_bench.cpp gpis_bench.cpp quality_bench.cpp nn_bench.cpp features_bench.cpp sim_bench.cpp)
set_target_properties(vhgrasp_bench PROPERTIES OUTPUT_NAME vhgrasp-bench RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(vhgrasp_bench PRIVATE vhgrasp::vhgrasp benchmark::benchmark)
target_compile_options(vhgrasp_bench PRIVATE -Wall -Wextra)
target_compile_definitions(vhgrasp_bench PRIVATE VHGRASP_SHARED_DATA_DIR="${VHGRASP_SHARED_DATA}"
                                                VHGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
