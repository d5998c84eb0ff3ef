#pragma once
// Partition files: JSON with the box, the dimensions and one object per region
// {"A", "b" (H-representation over theta), "K", "k" (law z = K theta + k), "Vq", "vl", "vc"
// (value function), "active", "center", "radius"}.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "mpqp/partition.hpp"

namespace empc::mpqp {

nlohmann::json partition_to_json(const Partition& part);
// Validated: every region's shapes agree with the box dimension and with each other.
Partition partition_from_json(const nlohmann::json& j, const std::string& source);
Partition load_partition(const std::filesystem::path& path);
void save_partition(const Partition& part, const std::filesystem::path& path);

}  // namespace empc::mpqp
