// A compile split into shards and linked (compile_shard, link_grid; `empc compile --shard K/N`,
// `empc link`): the linked blob is the one-shot compile's, byte for byte, with its report; the
// link names what is missing or does not fit. The CLI test runs the shards under GNU parallel.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/compile_grid.hpp"
#include "small_grid.hpp"
#include "tests/support/run_command.hpp"

using namespace empc::expl;
namespace fs = std::filesystem;
using empc::test::fresh_temp_dir;

namespace {

std::map<std::string, LinkSource> sources_of(const ShardResult& shard, const fs::path& dir) {
  std::map<std::string, LinkSource> out;
  for (const ShardEntry& e : shard.entries) out[e.key] = {dir, e.solved};
  return out;
}

// The figures of one controller's report that do not depend on the run (not its times).
std::string figures(const ControllerReport& r) {
  return r.name + " " + r.key + " " + std::to_string(r.regions) + " " + std::to_string(r.nodes) +
         " " + std::to_string(r.cached) + " " + std::to_string(r.bytes_float64) + " " +
         std::to_string(r.left_out.size());
}

using empc::test::CommandResult;

CommandResult run_in(const fs::path& dir, const std::string& command) {
  const std::string cmd = "cd '" + dir.string() + "' && " + command + " 2>&1";
  return empc::test::run_command(cmd);
}

// A compile's manifest without what two runs of the same compile may differ in: the measured
// times. (The paths are the same: both runs use the same relative paths in their own folder.)
nlohmann::json manifest_without_times(const fs::path& blob) {
  nlohmann::json m = nlohmann::json::parse(empc::read_file(blob.string() + ".json"));
  m.erase("seconds");
  for (nlohmann::json& c : m.at("per_controller")) {
    c.erase("solve_seconds");
    c.erase("tree_seconds");
  }
  return m;
}

// A cheaper design than small_design (the state limits at the first step only: tens of regions
// per FB controller instead of 171), and the same on the command line.
CompileOptions shard_design() {
  CompileOptions o = empc::test::small_design();
  o.formulation.design.constrained_steps = {1};
  return o;
}
const std::string kDesign = " --horizon 10 --blocks 1 --steps 1 --quiet";

}  // namespace

TEST(CompileShard, ShardsOnTwoMachinesLinkIntoTheOneShotBlob) {
  const empc::grids::Grid grid = empc::test::small_grid();
  CompileOptions o = shard_design();
  o.cache_dir = fresh_temp_dir("empc_test_shard_one");
  const CompileResult one = compile_grid(grid, o);

  // The distinct mpQPs in their order: each key at its first controller (formulation order).
  std::vector<std::string> numbered;
  for (const ControllerReport& r : one.controllers)
    if (std::find(numbered.begin(), numbered.end(), r.key) == numbered.end())
      numbered.push_back(r.key);
  ASSERT_EQ(static_cast<int>(numbered.size()), one.jobs);

  // Two machines, two caches: each shard solves its own share and nothing else.
  std::map<std::string, LinkSource> sources;
  int entries = 0;
  for (int k = 0; k < 2; ++k) {
    CompileOptions m = shard_design();
    m.cache_dir = fresh_temp_dir("empc_test_shard_" + std::to_string(k));
    const ShardResult shard = compile_shard(grid, m, k, 2);
    EXPECT_EQ(shard.jobs, one.jobs);
    EXPECT_EQ(shard.jobs_solved, static_cast<int>(shard.entries.size()));
    ASSERT_EQ(shard.entries.size(), 3u);  // 6 distinct mpQPs, numbers k, k + 2, k + 4
    for (std::size_t e = 0; e < 3; ++e)
      EXPECT_EQ(shard.entries[e].key, numbered[static_cast<std::size_t>(k) + 2 * e]);
    entries += static_cast<int>(shard.entries.size());
    sources.merge(sources_of(shard, m.cache_dir));
  }
  EXPECT_EQ(entries, one.jobs);
  EXPECT_EQ(static_cast<int>(sources.size()), one.jobs);

  CompileOptions l = shard_design();
  l.cache_dir = fresh_temp_dir("empc_test_shard_link");
  const CompileResult linked = link_grid(grid, l, sources);
  EXPECT_EQ(write_blob(linked.table, BlobScalar::Float64),
            write_blob(one.table, BlobScalar::Float64));
  EXPECT_EQ(write_blob(linked.table, BlobScalar::Float32),
            write_blob(one.table, BlobScalar::Float32));
  EXPECT_EQ(linked.jobs, one.jobs);
  EXPECT_EQ(linked.jobs_solved, one.jobs_solved);
  ASSERT_EQ(linked.controllers.size(), one.controllers.size());
  for (std::size_t c = 0; c < one.controllers.size(); ++c)
    EXPECT_EQ(figures(linked.controllers[c]), figures(one.controllers[c]));
  // The link's cache holds every entry, as the one-shot compile's does: verify's centres.
  for (const ControllerReport& r : one.controllers)
    EXPECT_EQ(load_centres(l.cache_dir, r.key, r.p), load_centres(o.cache_dir, r.key, r.p))
        << r.name;
}

TEST(CompileShard, ASecondRunOfAShardSolvesNothing) {
  const empc::grids::Grid grid = empc::test::small_grid();
  CompileOptions o = shard_design();
  o.cache_dir = fresh_temp_dir("empc_test_shard_again");
  const ShardResult first = compile_shard(grid, o, 1, 3);
  const ShardResult again = compile_shard(grid, o, 1, 3);
  EXPECT_EQ(first.entries.size(), 2u);  // numbers 1 and 4 of 6
  EXPECT_EQ(again.jobs_solved, 0);
  ASSERT_EQ(again.entries.size(), first.entries.size());
  for (std::size_t e = 0; e < first.entries.size(); ++e) {
    EXPECT_EQ(again.entries[e].key, first.entries[e].key);
    EXPECT_FALSE(again.entries[e].solved);
  }
  EXPECT_THROW(compile_shard(grid, o, 3, 3), empc::InputError);
  CompileOptions no_cache = shard_design();
  EXPECT_THROW(compile_shard(grid, no_cache, 0, 1), empc::InputError);
}

TEST(CompileShard, LinkNamesTheMpqpsNoShardHoldsAndADamagedEntry) {
  const empc::grids::Grid grid = empc::test::small_grid();
  CompileOptions o = shard_design();
  o.cache_dir = fresh_temp_dir("empc_test_shard_missing");
  const ShardResult shard = compile_shard(grid, o, 0, 2);
  CompileOptions l = shard_design();
  try {
    link_grid(grid, l, sources_of(shard, o.cache_dir));
    FAIL() << "expected an InputError";
  } catch (const empc::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("3 of 6 distinct mpQPs are in no shard"), std::string::npos) << what;
  }
  // Every mpQP present, one entry unreadable: the entry's file is named.
  const ShardResult other = compile_shard(grid, o, 1, 2);
  std::map<std::string, LinkSource> all = sources_of(shard, o.cache_dir);
  all.merge(sources_of(other, o.cache_dir));
  const std::string damaged = other.entries.front().key;
  std::ofstream(o.cache_dir / (damaged + ".json")) << "{\"format\": 3";
  try {
    link_grid(grid, l, all);
    FAIL() << "expected an InputError";
  } catch (const empc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(damaged + ".json"), std::string::npos) << e.what();
  }
}

// The README's recipe: two shards under GNU parallel into one cache, then link; the blob and its
// manifest are the one-shot compile's (the manifest up to the measured times).
TEST(CompileShardCli, TwoShardsUnderGnuParallelLinkIntoTheOneShotBlob) {
  const fs::path base = fresh_temp_dir("empc_test_shard_cli");
  ASSERT_EQ(run_in(base, "command -v parallel").code, 0)
      << "GNU parallel is not installed (scripts/install-deps.sh installs it)";
  empc::grids::save_grid(empc::test::file_shaped_grid(4), base / "grid.json");
  const std::string empc = std::string(EMPC_BINARY);
  fs::create_directories(base / "sharded");
  fs::create_directories(base / "one");
  const CommandResult shards =
      run_in(base / "sharded", "parallel --will-cite --halt now,fail=1 " + empc +
                                   " compile ../grid.json --shard {}/2 --cache shards --threads 1" +
                                   kDesign + " ::: 0 1");
  ASSERT_EQ(shards.code, 0) << shards.out;
  EXPECT_TRUE(fs::exists(base / "sharded/shards/shard-0-of-2.json"));
  EXPECT_TRUE(fs::exists(base / "sharded/shards/shard-1-of-2.json"));
  const CommandResult link =
      run_in(base / "sharded", empc + " link ../grid.json shards -o c.blob --quiet");
  ASSERT_EQ(link.code, 0) << link.out;
  const CommandResult one =
      run_in(base / "one", empc + " compile ../grid.json -o c.blob --threads 2" + kDesign);
  ASSERT_EQ(one.code, 0) << one.out;

  const std::string blob = empc::read_file(base / "one/c.blob");
  EXPECT_EQ(empc::read_file(base / "sharded/c.blob"), blob);
  EXPECT_GT(blob.size(), 1000u);
  const nlohmann::json manifest = manifest_without_times(base / "one/c.blob");
  EXPECT_EQ(manifest_without_times(base / "sharded/c.blob"), manifest);
  EXPECT_EQ(manifest.at("distinct_mpqps").get<int>(), 8);  // 4 sources x (FB, FF)
  EXPECT_EQ(manifest.at("solved").get<int>(), 8);
}

// What link refuses, each named: a missing shard, a shard of another design, another grid file.
TEST(CompileShardCli, LinkNamesAMissingShardAnotherDesignAndAnotherGrid) {
  const fs::path base = fresh_temp_dir("empc_test_shard_cli_errors");
  empc::grids::Grid grid = empc::test::file_shaped_grid(2);
  empc::grids::save_grid(grid, base / "grid.json");
  const std::string empc = std::string(EMPC_BINARY) + " ";
  ASSERT_EQ(run_in(base, empc + "compile grid.json --shard 0/2 --cache a" + kDesign).code, 0);
  const std::string other_design = " --horizon 8 --blocks 1 --steps 1 --quiet";
  ASSERT_EQ(run_in(base, empc + "compile grid.json --shard 1/2 --cache b" + other_design).code, 0);

  const CommandResult missing = run_in(base, empc + "link grid.json a -o x.blob");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.out.find("shard 1 of 2 missing"), std::string::npos) << missing.out;
  const CommandResult design = run_in(base, empc + "link grid.json a b -o x.blob");
  EXPECT_EQ(design.code, 1);
  EXPECT_NE(design.out.find("b/shard-1-of-2.json: key 'design'"), std::string::npos) << design.out;
  grid.points[0].u_ss(0) += 1;
  empc::grids::save_grid(grid, base / "other.json");
  const CommandResult other = run_in(base, empc + "link other.json a -o x.blob");
  EXPECT_EQ(other.code, 1);
  EXPECT_NE(other.out.find("a/shard-0-of-2.json: key 'grid_hash'"), std::string::npos) << other.out;
  const CommandResult twice = run_in(base, empc + "link grid.json a a/shard-0-of-2.json -o x.blob");
  EXPECT_EQ(twice.code, 1);
  EXPECT_NE(twice.out.find("given twice"), std::string::npos) << twice.out;
  EXPECT_FALSE(fs::exists(base / "x.blob"));
  EXPECT_EQ(run_in(base, empc + "compile grid.json --shard 2/2 --cache a" + kDesign).code, 1);
}
