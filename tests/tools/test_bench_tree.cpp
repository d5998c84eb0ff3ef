// `empc bench tree` on a real FB partition of the shipped design: both split rules' trees and the
// lattice leaves locate the right laws, the static worst case is what the blob's depth implies, and
// the figures the docs quote (docs/point_location.md) hold their direction: the law rule's tree is
// no larger and version 3's records are smaller than version 2's.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace {

std::string run_empc_stdout(const std::string& args, int* code) {
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

}  // namespace

TEST(BenchTree, BothRulesLocateTheLawsAndTheLawRuleIsNoLarger) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "empc_bench_tree";
  std::filesystem::create_directories(dir);
  const std::string part = (dir / "fb_6_10_part.json").string();
  const std::string problem =
      (std::filesystem::path(EMPC_SOURCE_DIR) / "tests/explicit/data/fb_6_10.json").string();
  int code = -1;
  run_empc_stdout("mpqp solve " + problem + " -o " + part + " --threads 1 --quiet", &code);
  ASSERT_EQ(code, 0);
  const std::string out =
      run_empc_stdout("bench tree " + part +
                          " --rules regions,laws,lattice --lattice-max-laws 8 --samples 2000 "
                          "--threads 1 --json",
                      &code);
  ASSERT_EQ(code, 0) << out;
  const nlohmann::json report = nlohmann::json::parse(out);
  ASSERT_EQ(report["rows"].size(), 3u);
  for (const nlohmann::json& row : report["rows"]) {
    SCOPED_TRACE(row["rule"].get<std::string>());
    EXPECT_EQ(row["wrong"], 0);
    EXPECT_GT(row["checked"].get<int>(), 2000);  // the samples inside regions and every centre
    EXPECT_LE(row["max_error"].get<double>(), 1e-8);
    const int depth = row["depth"];
    EXPECT_GT(depth, 0);
    const bool lattice = row["lattice_leaves"].get<int>() > 0;
    if (!lattice) {
      EXPECT_EQ(row["comparisons"], depth);
    }
    // With the leaf: a plane per level, then the leaf's laws' rows (p + 1 each).
    EXPECT_GE(row["worst_multiply_adds"].get<long>(), (lattice ? 2 : 1) * 2 * 9);
    EXPECT_EQ(row["multiply_adds"], (depth + 2) * 8);  // a plane per level, then 2 law rows
    EXPECT_LT(row["bytes_float32"].get<long>(), row["bytes_float64"].get<long>());
    EXPECT_EQ(row["bytes_float32_v2"].get<long>() - row["bytes_float32"].get<long>(),
              8 * row["splits"].get<long>() + 4);
  }
  EXPECT_EQ(report["rows"][0]["rule"], "regions");
  EXPECT_LE(report["rows"][1]["splits"].get<int>(), report["rows"][0]["splits"].get<int>());
  // The lattice leaves (law rule, at most 8 laws a leaf): fewer splits, fewer bytes.
  const nlohmann::json& lat = report["rows"][2];
  EXPECT_EQ(lat["rule"], "lattice 8");
  EXPECT_GT(lat["lattice_leaves"].get<int>(), 0);
  EXPECT_LE(lat["lattice_most_laws"].get<int>(), 8);
  EXPECT_LT(lat["splits"].get<int>(), report["rows"][1]["splits"].get<int>());
  EXPECT_LT(lat["bytes_float32"].get<long>(), report["rows"][1]["bytes_float32"].get<long>());
  std::filesystem::remove_all(dir);
}
