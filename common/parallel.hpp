#pragma once
// A parallel loop over independent items with dynamic scheduling (items may take very different
// times, as grid points do). The first exception thrown by any item stops the others from starting
// and is rethrown on the calling thread.
#include <cstddef>
#include <functional>

namespace empc {

// Number of worker threads to use by default: the hardware's, at least 1 (EMPC_THREADS overrides).
unsigned default_threads();

// Calls fn(i) for i in [0, n) on up to `threads` threads (0 = default_threads()).
void parallel_for(std::size_t n, const std::function<void(std::size_t)>& fn, unsigned threads = 0);

}  // namespace empc
