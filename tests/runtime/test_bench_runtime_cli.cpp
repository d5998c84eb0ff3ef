// `empc bench runtime --json` runs every mode and reports what the issue asks for.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace {

std::string run(const std::string& args) {
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf;
  while (pipe && fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  return out;
}

TEST(BenchRuntimeCli, SyntheticJsonHasEveryMode) {
  const auto j = nlohmann::json::parse(
      run("bench runtime --synthetic --depth 3 --steps 200 --no-callgrind --json"));
  ASSERT_EQ(j.at("modes").size(), 3u);
  EXPECT_EQ(j.at("max_depth"), 3);
  const char* names[] = {"fb", "lut-ff", "mpc-ff"};
  for (int m = 0; m < 3; ++m) {
    const auto& r = j.at("modes")[m];
    EXPECT_EQ(r.at("mode"), names[m]);
    EXPECT_GT(r.at("median_ns").get<double>(), 0.0);
    EXPECT_GE(r.at("max_ns").get<double>(), r.at("median_ns").get<double>());
    // full trees of depth 3: every step descends 3 levels per tree and corner
    EXPECT_EQ(r.at("levels_max"), (m == 2 ? 2 : 1) * 4 * 3);
    EXPECT_LE(r.at("macs_max").get<int>(), r.at("macs_bound").get<int>());
  }
}

TEST(BenchRuntimeCli, RejectsABadBlob) {
  const std::string bad = testing::TempDir() + "/not_a_blob.bin";
  FILE* f = std::fopen(bad.c_str(), "wb");
  std::fputs(
      "definitely not a controller blob, but long enough to hold a header ......"
      "...............................................................",
      f);
  std::fclose(f);
  const std::string cmd = std::string(EMPC_BINARY) + " bench runtime " + bad + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 1);
}

}  // namespace
