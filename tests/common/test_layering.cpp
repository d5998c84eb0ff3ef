// The pipeline's layering (docs/architecture.md): every library folder, and every stage of
// explicit/, includes only the ones before it. A back-pointing include would let a change in a
// later stage break an earlier one silently; this test reads every source file's includes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// The layer of a project path: its folder, and for explicit/ its stage. Files at explicit/'s top
// are the foundation (the table type, tolerances) except the driver compile_grid
// and its report's JSON, which come after the blob stage. -1: not a library file.
int layer(const std::string& path) {
  static const std::vector<std::pair<std::string, int>> prefixes = {
      {"runtime/", 0},
      {"empc/", 0},  // the C runtime's own headers
      {"common/", 1},
      {"grids/", 2},
      {"mpqp/", 2},
      {"explicit/controller_table.hpp", 3},
      {"explicit/tolerances.hpp", 3},

      {"explicit/formulate/", 4},
      {"explicit/reduce/", 5},
      {"explicit/locate/", 6},
      {"explicit/blob/", 7},
      {"explicit/compile_grid", 8},
      {"explicit/controller_json", 8},
      {"explicit/verify/", 9},
      {"explicit/synthetic/", 9},
      {"tools/engine/", 10},
      {"tools/plot/", 10},
      {"tools/sim/", 11},
      {"tools/cli/", 12}};
  for (const auto& [prefix, level] : prefixes) {
    if (path.rfind(prefix, 0) == 0) return level;
  }
  return -1;
}

// A file may include its own layer and earlier ones; grids/ and mpqp/ are peers that include
// neither the other (both stand on common/ only).
bool may_include(const std::string& from, const std::string& to) {
  const int a = layer(from), b = layer(to);
  if (a < 0 || b < 0) return true;
  const auto in = [](const std::string& path, const char* folder) {
    return path.rfind(folder, 0) == 0;
  };
  if ((in(from, "grids/") && in(to, "mpqp/")) || (in(from, "mpqp/") && in(to, "grids/")))
    return false;
  return b <= a;
}

std::vector<std::string> includes_of(const fs::path& file) {
  static const std::regex include(R"(^\s*#\s*include\s*"([a-z_]+/[^"]+)\")");
  std::vector<std::string> out;
  std::ifstream in(file);
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, include)) out.push_back(m[1]);
  }
  return out;
}

}  // namespace

TEST(Layering, RuleFlagsBackPointingIncludes) {
  EXPECT_TRUE(may_include("explicit/locate/tree.cpp", "explicit/reduce/reduce.hpp"));
  EXPECT_TRUE(may_include("explicit/verify/verify_grid.cpp", "explicit/compile_grid.hpp"));
  EXPECT_TRUE(may_include("tools/sim/study.cpp", "explicit/verify/table_eval.hpp"));
  EXPECT_FALSE(may_include("explicit/formulate/mpc_mpqp.cpp", "explicit/locate/tree.hpp"));
  EXPECT_FALSE(may_include("explicit/blob/blob_writer.cpp", "explicit/compile_grid.hpp"));
  EXPECT_FALSE(may_include("mpqp/solver.cpp", "explicit/controller_table.hpp"));
  EXPECT_FALSE(may_include("mpqp/solver.cpp", "grids/grid.hpp"));
  EXPECT_FALSE(may_include("runtime/src/step.c", "common/errors.hpp"));
  EXPECT_FALSE(may_include("tools/engine/engine.cpp", "tools/sim/study.hpp"));
}

TEST(Layering, EveryLibraryIncludesOnlyEarlierStages) {
  const fs::path root = EMPC_SOURCE_DIR;
  std::map<std::string, std::vector<std::string>> broken;
  std::size_t files = 0;
  for (const char* folder : {"common", "grids", "mpqp", "explicit", "runtime", "tools"}) {
    for (const auto& entry : fs::recursive_directory_iterator(root / folder)) {
      const std::string ext = entry.path().extension().string();
      if (!entry.is_regular_file() ||
          (ext != ".cpp" && ext != ".hpp" && ext != ".h" && ext != ".c"))
        continue;
      const std::string from = fs::relative(entry.path(), root).generic_string();
      ++files;
      for (const std::string& to : includes_of(entry.path())) {
        if (!may_include(from, to)) broken[from].push_back(to);
      }
    }
  }
  EXPECT_GT(files, 200u) << "the source tree was not found at " << root;
  for (const auto& [from, to] : broken) {
    for (const auto& t : to) ADD_FAILURE() << from << " includes " << t << ", a later stage";
  }
}
