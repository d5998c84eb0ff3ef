#pragma once
// The builder's answers (RegionBuilder::build) shared by all the explorations of one solve.
// Building is a pure function of the active set, and most sets are built again by other regions'
// explorations (on the 2-block tracking MPC, 81 % of the builds were of a set some exploration had
// built before: the QP's sets at degenerate points and the tight-subset search's candidates meet
// the same sets from every region around them). A hit returns the first build's answer, which is
// what a fresh build computes, bit for bit.
//
// Thread-safe (sharded by the set's hash, one mutex per shard). Memory is bounded: each shard
// keeps two generations, and when the current one exceeds its byte budget the older one is
// dropped (a set still in use comes back into the new generation on its next hit), so the cache
// holds at most about twice SharedBuildCache::kBudgetBytes.
#include <array>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "mpqp/active_set.hpp"
#include "mpqp/critical_region.hpp"

namespace empc::mpqp {

// The builder's answer for one active set: its rows when `ok` (LICQ and the lexicographic rule
// hold), nothing otherwise.
struct Built {
  bool ok = false;
  RegionRows rows;
};
using BuiltPtr = std::shared_ptr<const Built>;

class SharedBuildCache {
 public:
  static constexpr std::size_t kBudgetBytes = std::size_t{256} << 20;  // per generation
  // The answer for `active`, or null when it is not cached.
  BuiltPtr find(const std::vector<int>& active);
  void insert(const std::vector<int>& active, const BuiltPtr& built);

 private:
  using Map = std::unordered_map<std::vector<int>, BuiltPtr, ActiveSetHash>;
  static constexpr std::size_t kShards = 16;
  struct Shard {
    std::mutex mu;
    Map current, previous;
    std::size_t bytes = 0;  // of `current`
  };
  Shard& shard(const std::vector<int>& active) {
    return shards_[ActiveSetHash{}(active) % kShards];
  }
  static void put(Shard& s, const std::vector<int>& active, const BuiltPtr& built);
  std::array<Shard, kShards> shards_;
};

}  // namespace empc::mpqp
