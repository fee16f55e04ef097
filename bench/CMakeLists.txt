# Benchmarks (Google Benchmark). Run: build/bin/thead_bench [--benchmark_filter=...]
add_executable(thead_bench LabelsBench.cpp CoverageBench.cpp)
target_link_libraries(thead_bench PRIVATE thead::labels thead::phonetics thead::corpus benchmark::benchmark_main)
