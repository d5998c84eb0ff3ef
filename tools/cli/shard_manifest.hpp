#pragma once
// The partial result of `empc compile --shard K/N`: its cache entries (explicit/compile_grid.hpp,
// the same files a one-shot compile stores) plus this manifest, `shard-K-of-N.json` in the same
// directory, written last and atomically, so a manifest present means its entries are complete.
// `empc link` reads the manifests and checks that they make one compile (docs/compile.md
// "Sharded compile"):
//   - every shard 0..N-1 of one N, each once;
//   - the same grid file (its content hash), the same design flags, the same compiler code;
//   - every distinct mpQP of the grid and design in exactly one shard (link_grid checks the
//     entries against the grid's own mpQPs).
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "explicit/compile_grid.hpp"
#include "tools/cli/compile_options.hpp"

namespace empc::cli {

struct ShardManifest {
  std::filesystem::path path;  // the manifest file; its entries are in the same directory
  int shard = 0, shards = 1;   // K and N of --shard K/N
  std::string grid;            // the grid file as the shard was given it (for messages)
  std::string grid_hash;       // content_hash of the grid file's bytes
  std::string code_hash;       // compiler_code_hash of the build that ran the shard
  std::string version;         // EMPC_VERSION of that build (for messages)
  nlohmann::json design;       // compile_settings_json of the shard's design flags
  int distinct_mpqps = 0;      // of the whole compile
  std::vector<expl::ShardEntry> entries;
  double seconds = 0;  // the shard's wall time
};

std::filesystem::path shard_manifest_path(const std::filesystem::path& dir, int shard, int shards);
// Parses "K/N" (0 <= K < N); InputError naming --shard otherwise.
std::pair<int, int> parse_shard(const std::string& text);

// Writes the manifest of a finished shard atomically to shard_manifest_path(cache, K, N).
ShardManifest write_shard_manifest(const std::filesystem::path& cache, int shard, int shards,
                                   const std::string& grid, const CompileSettings& design,
                                   const expl::ShardResult& result);
// InputError naming the file, the key and what was expected.
ShardManifest read_shard_manifest(const std::filesystem::path& path);

// Every shard manifest the arguments name: a file is one, a directory gives each
// shard-*-of-*.json in it. InputError for an argument that names none.
std::vector<ShardManifest> find_shard_manifests(const std::vector<std::string>& args);

struct LinkInputs {
  CompileSettings design;                           // the shards' common design
  std::map<std::string, expl::LinkSource> sources;  // by cache key
};
// The checks above (all but the last, which is link_grid's), against the grid file link was given
// (its content hash); InputError naming the manifest that does not fit and what was expected.
LinkInputs check_shards(const std::vector<ShardManifest>& shards, const std::string& grid_file);

}  // namespace empc::cli
