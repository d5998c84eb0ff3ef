#pragma once
// Active sets are ascending vectors of constraint indices; a hash for sets of them.
#include <cstdint>
#include <vector>

namespace empc::mpqp {

struct ActiveSetHash {
  std::size_t operator()(const std::vector<int>& v) const {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the indices
    for (int x : v) {
      h ^= static_cast<std::uint64_t>(x) + 1;
      h *= 1099511628211ull;
    }
    return static_cast<std::size_t>(h);
  }
};

}  // namespace empc::mpqp
