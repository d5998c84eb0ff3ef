# Google Benchmark programs (EMPC_BENCHMARKS). bench_runtime times the C runtime's step on
# synthetic trees and, given --blob and --grid, on a closed-loop WHTC run next to the online QPs.
add_executable(bench_runtime bench_runtime.cpp)
target_link_libraries(bench_runtime PRIVATE empc_tools benchmark::benchmark)
empc_warnings(bench_runtime)
