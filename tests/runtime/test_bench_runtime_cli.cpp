// `empc bench runtime --json` runs every mode and reports what the issue asks for.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "empc/blob_format.h"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/synthetic/synthetic_table.hpp"
#include "real_grid_blob.hpp"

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

// The static worst case `bench runtime` prints is the blob header's (the deepest tree, the most
// laws and masks of a lattice leaf), and no replayed step's counted work exceeds it: on a
// synthetic grid whose every other leaf is a lattice leaf of 5 laws.
TEST(BenchRuntimeCli, StaticBoundIsTheHeadersAndHolds) {
  const auto j = nlohmann::json::parse(run(
      "bench runtime --synthetic --depth 3 --lattice-laws 5 --steps 3000 --no-callgrind --json"));
  // the blob the bench wrote: the same spec, so the same bytes
  empc::expl::SyntheticTableSpec spec;
  spec.n_speed = 9;
  spec.n_fuel = 11;
  spec.depth = 3;
  spec.laws = 64;
  spec.two_variants = true;
  spec.lattice_laws = 5;
  const std::vector<std::uint8_t> blob =
      empc::expl::write_blob(empc::expl::synthetic_table(spec), empc::expl::BlobScalar::Float32);
  ASSERT_EQ(j.at("bytes").get<std::size_t>(), blob.size());
  const auto header = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(blob[at + i]) << (8 * i);
    return v;
  };
  const unsigned depth = header(EMPC_H_MAX_DEPTH), laws = header(EMPC_H_MAX_LAT_LAWS);
  const unsigned terms = header(EMPC_H_MAX_LAT_TERMS);
  ASSERT_EQ(laws, 5u);
  EXPECT_EQ(j.at("max_depth"), depth);
  EXPECT_EQ(j.at("max_lattice_laws"), laws);
  EXPECT_EQ(j.at("max_lattice_terms"), terms);
  for (int m = 0; m < 3; ++m) {
    const auto& r = j.at("modes")[m];
    unsigned levels = 0, n_laws = 0, macs = 0, comparisons = 0;
    for (const unsigned p : {8u, 4u}) {  // FB, and FF in FF MPC mode
      if (p == 4 && m != 2) continue;
      levels += 4 * depth;
      n_laws += 4 * laws;
      macs += 4 * (depth * p + laws * 2 * p);
      comparisons += 4 * (depth + 2 * terms * (laws + 1));
    }
    EXPECT_EQ(r.at("levels_bound"), levels) << m;
    EXPECT_EQ(r.at("laws_bound"), n_laws) << m;
    EXPECT_EQ(r.at("macs_bound"), macs) << m;
    EXPECT_EQ(r.at("comparisons_bound"), comparisons) << m;
    EXPECT_LE(r.at("levels_max").get<unsigned>(), levels) << m;
    EXPECT_LE(r.at("laws_max").get<unsigned>(), n_laws) << m;
    EXPECT_LE(r.at("macs_max").get<unsigned>(), macs) << m;
    EXPECT_GT(r.at("laws_max").get<unsigned>(), (m == 2 ? 8u : 4u)) << m;  // lattices were hit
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

// On the real grid, with a blob of its unconstrained laws and the shipped design's manifest: the
// closed-loop inputs, instructions from callgrind (not under the sanitizers: valgrind cannot
// run them), the online comparisons and the goals, every figure present and finite.
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCallgrind = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kCallgrind = false;
#else
constexpr bool kCallgrind = true;
#endif
#else
constexpr bool kCallgrind = true;
#endif

TEST(BenchRuntimeCli, ClosedLoopJsonHasEveryFigure) {
  const bool callgrind = kCallgrind && std::system("valgrind --version >/dev/null 2>&1") == 0;
  const std::string args = "bench runtime '" + empc::test::unconstrained_blob_file() +
                           "' --grid '" + empc::sim::test::real_grid_file().string() +
                           "' --steps 300 --passes 2 --online-steps 20 --online-windows 2"
                           " --callgrind-steps 20 --quiet --json" +
                           (callgrind ? "" : " --no-callgrind");
  const std::string out = run(args);
  const auto j = nlohmann::json::parse(out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << out;
  EXPECT_NE(j.at("inputs").get<std::string>().find("WHTC closed loop"), std::string::npos);
  EXPECT_NE(j.at("design").get<std::string>().find(".json"), std::string::npos);  // the manifest
  ASSERT_EQ(j.at("modes").size(), 3u);
  const char* names[] = {"fb", "lut-ff", "mpc-ff"};
  std::vector<std::string> keys = {"median_ns",
                                   "max_ns",
                                   "p99_ns",
                                   "online_median_ns",
                                   "online_blocked_median_ns",
                                   "online_blocked_step_median_ns",
                                   "macs_mean"};
  if (callgrind) keys.insert(keys.end(), {"instructions_mean", "instructions_max"});
  for (int m = 0; m < 3; ++m) {
    const auto& r = j.at("modes")[m];
    EXPECT_EQ(r.at("mode"), names[m]);
    EXPECT_EQ(r.at("steps"), 300);
    for (const std::string& k : keys) {
      ASSERT_TRUE(r.contains(k) && r.at(k).is_number()) << names[m] << " " << k << ": " << r.dump();
      EXPECT_TRUE(std::isfinite(r.at(k).get<double>())) << names[m] << " " << k;
      EXPECT_GT(r.at(k).get<double>(), 0.0) << names[m] << " " << k;
    }
    EXPECT_GE(r.at("max_ns").get<double>(), r.at("median_ns").get<double>());
    if (callgrind) {
      EXPECT_GE(r.at("instructions_max").get<double>(), r.at("instructions_mean").get<double>());
    }
    // the online step solves QPs: far more work than a table look-up
    EXPECT_GT(r.at("online_median_ns").get<double>(), r.at("median_ns").get<double>());
    EXPECT_EQ(r.at("online_steps"), 20);
    // unconstrained laws: one leaf, no levels
    EXPECT_EQ(r.at("levels_max"), 0);
  }
  ASSERT_EQ(j.at("goals").size(), 7u);
  for (const auto& g : j.at("goals")) EXPECT_TRUE(g.at("met").is_boolean());
}

}  // namespace
