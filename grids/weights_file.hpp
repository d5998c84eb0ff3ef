#pragma once
// A weights file: the four MPC weights of each of the seven tuning regions, without the rest of a
// grid config, so that a tuning result can be applied to a grid that is already built (the
// weights do not enter the calibration or the identification) and a reference design's tuned
// weights can ship beside the grid config.
//   {"format": "empc-weights", "version": 1, "regions": [{"name", "Q_e", "R", "Q_ff", "R_ff"}],
//    "provenance": {...}}
// The regions must be the grid's, by count, order and name.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "grids/grid.hpp"

namespace empc::grids {

void save_weights(const std::vector<TuningRegion>& regions, const nlohmann::json& provenance,
                  const std::filesystem::path& path);

// Strict: InputError naming the file and key for a wrong format, version, region list or weight.
std::vector<TuningWeights> load_weights(const std::filesystem::path& path,
                                        const std::vector<TuningRegion>& regions);

// `grid` with the file's weights in every region.
Grid with_weights(Grid grid, const std::filesystem::path& path);

}  // namespace empc::grids
