find_package(benchmark REQUIRED)
# build/bin/scrollgrid_bench: every tests/benchmarks/*_bench.cc in one Google Benchmark binary.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
add_executable(scrollgrid_bench ${BENCH_SOURCES})
target_link_libraries(scrollgrid_bench PRIVATE scrollgrid_test_support benchmark::benchmark_main scrollgrid_options)
