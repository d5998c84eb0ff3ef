#include "mpqp/partition_io.hpp"

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"

namespace empc::mpqp {

nlohmann::json partition_to_json(const Partition& part) {
  nlohmann::json j;
  j["name"] = part.name;
  j["theta_lb"] = to_json_vector(part.theta_lb);
  j["theta_ub"] = to_json_vector(part.theta_ub);
  j["p"] = part.theta_lb.size();
  j["n"] = part.regions.empty() ? 0 : part.regions.front().K.rows();
  nlohmann::json regions = nlohmann::json::array();
  for (const Region& r : part.regions) {
    nlohmann::json o;
    o["A"] = to_json(r.Ath);
    o["b"] = to_json_vector(r.bth);
    o["K"] = to_json(r.K);
    o["k"] = to_json_vector(r.k);
    o["Vq"] = to_json(r.Vq);
    o["vl"] = to_json_vector(r.vl);
    o["vc"] = r.vc;
    o["active"] = r.active;
    o["center"] = to_json_vector(r.center);
    o["radius"] = r.radius;
    regions.push_back(std::move(o));
  }
  j["regions"] = std::move(regions);
  return j;
}

Partition partition_from_json(const nlohmann::json& j, const std::string& source) {
  const JsonReader r(j, source);
  Partition part;
  part.name = r.string_or("name", "");
  part.theta_lb = r.vector("theta_lb");
  const int p = static_cast<int>(part.theta_lb.size());
  part.theta_ub = r.vector("theta_ub", p);
  const int n = r.integer("n");
  const std::vector<JsonReader> regs = r.array_of_objects("regions");
  part.regions.reserve(regs.size());
  for (const JsonReader& o : regs) {
    Region g;
    g.Ath = o.matrix("A", -1, p);
    const int q = static_cast<int>(g.Ath.rows());
    g.bth = o.vector("b", q);
    g.K = o.matrix("K", n, p);
    g.k = o.vector("k", n);
    g.Vq = o.matrix("Vq", p, p);
    g.vl = o.vector("vl", p);
    g.vc = o.number("vc");
    g.center = o.vector("center", p);
    g.radius = o.number("radius");
    if (!o.has("active")) o.fail("active", "a list of constraint indices", "nothing");
    const nlohmann::json& act = o.doc().at("active");
    if (!act.is_array()) o.fail("active", "a list of constraint indices");
    for (const auto& v : act) {
      if (!v.is_number_integer() || v.get<long>() < 0) o.fail("active", "non-negative integers");
      g.active.push_back(v.get<int>());
    }
    part.regions.push_back(std::move(g));
  }
  return part;
}

Partition load_partition(const std::filesystem::path& path) {
  const JsonReader r = JsonReader::from_file(path);
  return partition_from_json(r.doc(), path.string());
}

void save_partition(const Partition& part, const std::filesystem::path& path) {
  write_file_atomic(path, partition_to_json(part).dump() + "\n");
}

}  // namespace empc::mpqp
