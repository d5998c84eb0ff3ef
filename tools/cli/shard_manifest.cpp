#include "tools/cli/shard_manifest.hpp"

#include <algorithm>
#include <cstdio>
#include <regex>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"

namespace empc::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "empc-compile-shard";
constexpr int kVersion = 1;

nlohmann::json entries_json(const std::vector<expl::ShardEntry>& entries) {
  nlohmann::json out = nlohmann::json::array();
  for (const expl::ShardEntry& e : entries)
    out.push_back({{"key", e.key}, {"name", e.name}, {"solved", e.solved}});
  return out;
}

std::vector<expl::ShardEntry> entries_from(const JsonReader& r) {
  std::vector<expl::ShardEntry> out;
  for (const JsonReader& e : r.array_of_objects("entries"))
    out.push_back({e.string("key"), e.string("name"), e.boolean("solved")});
  return out;
}

// The first differences between shards that make them parts of different compiles.
void check_same_compile(const ShardManifest& first, const ShardManifest& m) {
  const std::string at = m.path.string() + ": key '";
  if (m.shards != first.shards)
    throw InputError(at + "shards': expected N = " + std::to_string(first.shards) + " as in " +
                     first.path.string() + ", got " + std::to_string(m.shards) +
                     " (the shards of one compile share N)");
  if (m.design != first.design)
    throw InputError(at + "design': expected the design of " + first.path.string() + " (" +
                     first.design.dump() + "), got " + m.design.dump());
  if (m.distinct_mpqps != first.distinct_mpqps)
    throw InputError(at + "distinct_mpqps': expected " + std::to_string(first.distinct_mpqps) +
                     " as in " + first.path.string() + ", got " + std::to_string(m.distinct_mpqps));
}

// The shard came from this grid file and this build's compiler.
void check_origin(const ShardManifest& m, const std::string& grid_file,
                  const std::string& grid_hash) {
  const std::string at = m.path.string() + ": key '";
  if (m.grid_hash != grid_hash)
    throw InputError(at + "grid_hash': expected the hash of " + grid_file + " (" + grid_hash +
                     "); the shard was compiled from " + m.grid + " (" + m.grid_hash +
                     "), another grid file");
  if (m.code_hash != expl::compiler_code_hash())
    throw InputError(at + "code_hash': expected this build's compiler code " +
                     expl::compiler_code_hash() + " (empc " + EMPC_VERSION +
                     "); the shard ran a build with " + m.code_hash + " (empc " + m.version +
                     "): compile every shard and link with one build");
}

// Every K in 0..N-1 once.
void check_indices(const std::vector<ShardManifest>& shards) {
  const int n = shards.front().shards;
  std::vector<const ShardManifest*> by_index(static_cast<std::size_t>(n), nullptr);
  for (const ShardManifest& m : shards) {
    const ShardManifest*& slot = by_index[static_cast<std::size_t>(m.shard)];
    if (slot)
      throw InputError(m.path.string() + ": shard " + std::to_string(m.shard) + " of " +
                       std::to_string(n) + " is given twice (also " + slot->path.string() + ")");
    slot = &m;
  }
  std::string missing;
  for (int k = 0; k < n; ++k)
    if (!by_index[static_cast<std::size_t>(k)])
      missing += (missing.empty() ? "" : ", ") + std::to_string(k);
  if (!missing.empty())
    throw InputError("link: shard " + missing + " of " + std::to_string(n) +
                     " missing (no shard-K-of-" + std::to_string(n) + ".json among the " +
                     std::to_string(shards.size()) + " found); run `empc compile --shard K/" +
                     std::to_string(n) + "` for each");
}

}  // namespace

fs::path shard_manifest_path(const fs::path& dir, int shard, int shards) {
  return dir / ("shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".json");
}

std::pair<int, int> parse_shard(const std::string& text) {
  static const std::regex form(R"(^(\d{1,6})/(\d{1,6})$)");
  std::smatch m;
  if (std::regex_match(text, m, form)) {
    const int k = std::stoi(m[1]), n = std::stoi(m[2]);
    if (n >= 1 && k < n) return {k, n};
  }
  throw InputError("option --shard: expected K/N with 0 <= K < N (e.g. 0/4), got '" + text + "'");
}

ShardManifest write_shard_manifest(const fs::path& cache, int shard, int shards,
                                   const std::string& grid, const CompileSettings& design,
                                   const expl::ShardResult& result) {
  ShardManifest m;
  m.path = shard_manifest_path(cache, shard, shards);
  m.shard = shard;
  m.shards = shards;
  m.grid = grid;
  m.grid_hash = expl::content_hash(read_file(grid));
  m.code_hash = expl::compiler_code_hash();
  m.version = EMPC_VERSION;
  m.design = compile_settings_json(design);
  m.distinct_mpqps = result.jobs;
  m.entries = result.entries;
  m.seconds = result.seconds;
  const nlohmann::json j = {{"format", kFormat},
                            {"version", kVersion},
                            {"shard", m.shard},
                            {"shards", m.shards},
                            {"grid", m.grid},
                            {"grid_hash", m.grid_hash},
                            {"code_hash", m.code_hash},
                            {"empc_version", m.version},
                            {"design", m.design},
                            {"distinct_mpqps", m.distinct_mpqps},
                            {"solved", result.jobs_solved},
                            {"regions", result.regions},
                            {"seconds", m.seconds},
                            {"entries", entries_json(m.entries)}};
  write_file_atomic(m.path, j.dump(1) + "\n");
  return m;
}

ShardManifest read_shard_manifest(const fs::path& path) {
  const JsonReader r = JsonReader::from_file(path);
  if (r.string_or("format", "") != kFormat)
    r.fail("format", std::string("\"") + kFormat + "\" (a manifest of `empc compile --shard`)");
  if (r.integer("version") != kVersion) r.fail("version", std::to_string(kVersion));
  ShardManifest m;
  m.path = path;
  m.shards = r.integer("shards");
  if (m.shards < 1) r.fail("shards", "N >= 1");
  m.shard = r.integer("shard");
  if (m.shard < 0 || m.shard >= m.shards) r.fail("shard", "K in 0..N-1");
  m.grid = r.string("grid");
  m.grid_hash = r.string("grid_hash");
  m.code_hash = r.string("code_hash");
  m.version = r.string("empc_version");
  if (!r.has("design") || !r.doc().at("design").is_object()) r.fail("design", "an object");
  m.design = r.doc().at("design");
  m.distinct_mpqps = r.integer("distinct_mpqps");
  m.entries = entries_from(r);
  m.seconds = r.number("seconds");
  return m;
}

std::vector<ShardManifest> find_shard_manifests(const std::vector<std::string>& args) {
  static const std::regex name(R"(^shard-\d+-of-\d+\.json$)");
  std::vector<ShardManifest> out;
  for (const std::string& arg : args) {
    if (!fs::is_directory(arg)) {
      out.push_back(read_shard_manifest(arg));
      continue;
    }
    std::vector<fs::path> found;
    for (const fs::directory_entry& e : fs::directory_iterator(arg))
      if (std::regex_match(e.path().filename().string(), name)) found.push_back(e.path());
    if (found.empty())
      throw InputError(arg +
                       ": expected shard manifests shard-K-of-N.json (written by "
                       "`empc compile --shard K/N --cache " +
                       arg + "`), found none");
    std::sort(found.begin(), found.end());  // the order the directory lists them in is not fixed
    for (const fs::path& p : found) out.push_back(read_shard_manifest(p));
  }
  return out;
}

LinkInputs check_shards(const std::vector<ShardManifest>& shards, const std::string& grid_file) {
  if (shards.empty()) throw InputError("link: expected at least one shard manifest");
  const std::string grid_hash = expl::content_hash(read_file(grid_file));
  for (const ShardManifest& m : shards) {
    check_same_compile(shards.front(), m);
    check_origin(m, grid_file, grid_hash);
  }
  check_indices(shards);
  LinkInputs in;
  in.design =
      compile_settings_from_json(shards.front().design, shards.front().path.string() + " design");
  std::map<std::string, const ShardManifest*> owner;
  for (const ShardManifest& m : shards)
    for (const expl::ShardEntry& e : m.entries) {
      const auto [it, fresh] = owner.emplace(e.key, &m);
      if (!fresh)
        throw InputError(m.path.string() + ": entry " + e.name + " (key " + e.key +
                         ") is also in " + it->second->path.string() +
                         "; expected each distinct mpQP in exactly one shard");
      const fs::path dir = m.path.parent_path();
      in.sources[e.key] = {dir.empty() ? fs::path(".") : dir, e.solved};
    }
  return in;
}

}  // namespace empc::cli
