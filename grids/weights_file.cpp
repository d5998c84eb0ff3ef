#include "grids/weights_file.hpp"

#include "common/atomic_file.hpp"
#include "common/json_read.hpp"

namespace empc::grids {

namespace {

constexpr const char* kFormat = "empc-weights";
constexpr int kVersion = 1;

}  // namespace

void save_weights(const std::vector<TuningRegion>& regions, const nlohmann::json& provenance,
                  const std::filesystem::path& path) {
  nlohmann::json list = nlohmann::json::array();
  for (const TuningRegion& r : regions)
    list.push_back({{"name", r.name},
                    {"Q_e", to_json(r.weights.Q_e)},
                    {"R", to_json(r.weights.R)},
                    {"Q_ff", to_json(r.weights.Q_ff)},
                    {"R_ff", to_json(r.weights.R_ff)}});
  const nlohmann::json doc = {
      {"format", kFormat}, {"version", kVersion}, {"regions", list}, {"provenance", provenance}};
  write_file_atomic(path, doc.dump(2) + "\n");
}

std::vector<TuningWeights> load_weights(const std::filesystem::path& path,
                                        const std::vector<TuningRegion>& regions) {
  const JsonReader r = JsonReader::from_file(path);
  if (r.string("format") != kFormat) r.fail("format", std::string("\"") + kFormat + "\"");
  if (r.integer("version") != kVersion) r.fail("version", std::to_string(kVersion));
  const std::vector<JsonReader> list = r.array_of_objects("regions");
  if (list.size() != regions.size())
    r.fail("regions", std::to_string(regions.size()) + " regions, those of the grid",
           std::to_string(list.size()));
  std::vector<TuningWeights> w;
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (list[i].string("name") != regions[i].name)
      list[i].fail("name",
                   "'" + regions[i].name + "' (the grid's region " + std::to_string(i) + ")");
    w.push_back(read_tuning_weights(list[i]));
  }
  return w;
}

Grid with_weights(Grid grid, const std::filesystem::path& path) {
  const std::vector<TuningWeights> w = load_weights(path, grid.regions);
  for (std::size_t i = 0; i < w.size(); ++i) grid.regions[i].weights = w[i];
  return grid;
}

}  // namespace empc::grids
