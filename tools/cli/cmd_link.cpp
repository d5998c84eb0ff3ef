// `empc link GRID SHARD... -o BLOB`: the blob of a compile that ran as `empc compile --shard K/N`
// on one or several machines, from the shards' cache entries and manifests (shard_manifest.hpp).
// Nothing is solved; the blob and its manifest are written by the same code as the one-shot
// compile's (compile_outputs.hpp), from the same table, so they are the same bytes.
#include <filesystem>

#include "explicit/compile_grid.hpp"
#include "grids/grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"
#include "tools/cli/compile_outputs.hpp"
#include "tools/cli/shard_manifest.hpp"

namespace empc::cli {
namespace {

namespace fs = std::filesystem;

struct LinkArgs {
  std::string grid, cache;
  std::vector<std::string> shards;
  BlobOutputArgs blob;
  bool quiet = false, json = false;
};

void run_link(const LinkArgs& a) {
  const Output out(a.json);
  const LinkInputs in = check_shards(find_shard_manifests(a.shards), a.grid);
  const grids::Grid grid = grids::load_grid(a.grid);
  expl::CompileOptions o = compile_options(in.design);
  o.quiet = a.quiet;
  o.cache_dir = a.cache.empty() ? default_cache_dir(a.blob.output) : fs::path(a.cache);
  const expl::CompileResult res = expl::link_grid(grid, o, in.sources);
  write_compile_outputs(a.grid, a.blob, o.cache_dir, in.design, res, a.quiet, out);
}

}  // namespace

void register_link(CLI::App& app) {
  CLI::App* c = app.add_subcommand(
      "link", "Assemble the blob of a sharded compile (`empc compile --shard K/N`)");
  auto a = std::make_shared<LinkArgs>();
  c->add_option("grid", a->grid, "the grid file every shard was compiled from")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("shards", a->shards,
                "shard manifests (shard-K-of-N.json), or directories holding them (the shards' "
                "--cache)")
      ->required()
      ->check(CLI::ExistingPath);
  add_blob_output_options(*c, a->blob);
  c->add_option("--cache", a->cache,
                "cache directory that receives every shard's entries, for `empc verify` "
                "(default: empc-cache next to the blob)");
  c->add_flag("--quiet", a->quiet, "no progress lines and no per-controller table");
  c->add_flag("--json", a->json, "print a JSON report on stdout");
  c->callback([a] { run_link(*a); });
}

}  // namespace empc::cli
