#include "mpqp/build_cache.hpp"

namespace empc::mpqp {
namespace {

// Approximate heap bytes of one entry (its key, rows, law and the map's node).
std::size_t entry_bytes(const std::vector<int>& active, const Built& b) {
  const RegionRows& r = b.rows;
  return 96 + sizeof(int) * (active.size() + r.tags.size()) +
         sizeof(double) *
             static_cast<std::size_t>(r.A.size() + r.b.size() + r.K.size() + r.k.size());
}

}  // namespace

BuiltPtr SharedBuildCache::find(const std::vector<int>& active) {
  Shard& s = shard(active);
  const std::lock_guard<std::mutex> lock(s.mu);
  if (auto it = s.current.find(active); it != s.current.end()) return it->second;
  auto it = s.previous.find(active);
  if (it == s.previous.end()) return nullptr;
  BuiltPtr b = it->second;  // still in use: into the current generation
  s.previous.erase(it);
  put(s, active, b);
  return b;
}

void SharedBuildCache::insert(const std::vector<int>& active, const BuiltPtr& built) {
  Shard& s = shard(active);
  const std::lock_guard<std::mutex> lock(s.mu);
  put(s, active, built);
}

void SharedBuildCache::put(Shard& s, const std::vector<int>& active, const BuiltPtr& built) {
  if (!s.current.emplace(active, built).second) return;
  s.bytes += entry_bytes(active, *built);
  if (s.bytes <= kBudgetBytes / kShards) return;
  s.previous = std::move(s.current);
  s.current = Map();
  s.bytes = 0;
}

}  // namespace empc::mpqp
