#pragma once
// A grid config that load_grid_config must reject: written to a temporary file of its own, the
// error returned (empty when the file was accepted) so a test can check it names the field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "grids/grid_config.hpp"

namespace empc::test {

inline std::filesystem::path config_file(const std::string& tag) {
  return std::filesystem::temp_directory_path() /
         ("empc_test_" + tag + "_" + std::to_string(::getpid()) + ".json");
}

// The error load_grid_config gives for `cfg` written to `path`, or "" if it accepts it.
inline std::string config_error(const nlohmann::json& cfg, const std::filesystem::path& path) {
  write_file_atomic(path, cfg.dump(1));
  try {
    (void)grids::load_grid_config(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// `cfg` is rejected with an error naming the file and `field`.
inline void expect_config_rejected(const nlohmann::json& cfg, const std::string& field,
                                   const std::filesystem::path& path) {
  const std::string what = config_error(cfg, path);
  if (what.empty()) {
    ADD_FAILURE() << "no error for " << field;
    return;
  }
  EXPECT_NE(what.find(path.string()), std::string::npos) << what;
  EXPECT_NE(what.find(field), std::string::npos) << what;
}

}  // namespace empc::test
