#include "tools/sim/training.hpp"

#include <algorithm>

#include "common/error.hpp"

namespace empc::sim {

const std::vector<std::string>& default_training_names() {
  static const std::vector<std::string> names = {"steps",  "mismatch",  "idle",
                                                 "random", "setpoints", "fullload"};
  return names;
}

std::vector<Scenario> training_set(const std::vector<std::string>& names, const grids::Grid& grid,
                                   const engine::EngineParameters& params, unsigned long seed,
                                   const std::string& where) {
  if (names.empty()) throw InputError(where + ": expected at least one scenario");
  std::vector<Scenario> set;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "whtc")
      throw InputError(where + ": 'whtc' is the test cycle; the tuning must not see it");
    if (std::find(names.begin(), names.begin() + static_cast<long>(i), names[i]) !=
        names.begin() + static_cast<long>(i))
      throw InputError(where + ": '" + names[i] + "' given twice");
    set.push_back(
        make_scenario(names[i], params, {}, grid.dt_s, where, ScenarioContext{&grid, seed}));
  }
  return set;
}

}  // namespace empc::sim
