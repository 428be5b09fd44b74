# Google Benchmark micro-benchmarks (bench_micro) and the zero-cost check for the traversal
# counters (bench_counters, built twice: once as is and once with the counting statements
# stripped from the BVH's source).
add_executable(bench_micro micro.cpp)
target_link_libraries(bench_micro PRIVATE rb_harness benchmark::benchmark)
