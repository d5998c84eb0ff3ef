#pragma once
// The machine's latency of one dependent load, measured by chasing pointers through a buffer of
// a given size in a random order of its cache lines (so neither the prefetchers nor the line's
// neighbours help). `empc bench runtime` prints it next to the step times: a step whose blob
// lines were evicted costs about (levels of the longest descent chain) x (this latency), which is
// what separates its cold worst step from its hot one on a given machine.
#include <cstddef>

namespace empc::cli::benchrt {

// Mean ns per load over `loads` dependent loads through `bytes` (rounded to whole 64-byte
// lines, at least two), after one untimed lap. Deterministic order (fixed seed).
double dependent_load_ns(std::size_t bytes, long loads);

}  // namespace empc::cli::benchrt
