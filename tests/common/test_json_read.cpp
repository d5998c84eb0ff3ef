#include <gtest/gtest.h>

#include <filesystem>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"

using empc::InputError;
using empc::JsonReader;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(JsonReader, NamesFileKeyAndExpectation) {
  JsonReader r(nlohmann::json::parse(R"({"w": {"Q": [[1, 2], [3]]}, "x": "a"})"), "cfg.json");
  const std::string e1 = error_of([&] { r.object("w").matrix("Q", 2, 2); });
  EXPECT_NE(e1.find("cfg.json"), std::string::npos) << e1;
  EXPECT_NE(e1.find("'w.Q'"), std::string::npos) << e1;
  EXPECT_NE(e1.find("row 1"), std::string::npos) << e1;
  const std::string e2 = error_of([&] { r.number("x"); });
  EXPECT_NE(e2.find("finite number"), std::string::npos) << e2;
  const std::string e3 = error_of([&] { r.number("missing"); });
  EXPECT_NE(e3.find("missing"), std::string::npos) << e3;
}

TEST(JsonReader, ReadsMatricesRowMajorAndVectors) {
  JsonReader r(nlohmann::json::parse(R"({"M": [[1, 2, 3], [4, 5, 6]], "v": [[7], [8]]})"), "m");
  const Eigen::MatrixXd M = r.matrix("M");
  ASSERT_EQ(M.rows(), 2);
  ASSERT_EQ(M.cols(), 3);
  EXPECT_EQ(M(1, 0), 4.0);
  EXPECT_EQ(r.vector("v", 2)(1), 8.0);
  EXPECT_EQ(empc::to_json(M), r.doc()["M"]);
}

TEST(AtomicFile, FailedWriteLeavesOldContentAndNoTemporary) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "empc_test_atomic";
  fs::remove_all(dir);
  const fs::path file = dir / "out.txt";
  empc::write_file_atomic(file, "first");
  EXPECT_EQ(empc::read_file(file), "first");
  // Writing to a path whose "parent" is a regular file must fail and leave `file` intact.
  EXPECT_THROW(empc::write_file_atomic(file / "child.txt", "x"), InputError);
  EXPECT_EQ(empc::read_file(file), "first");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}
