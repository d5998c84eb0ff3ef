#include "explicit/controller_json.hpp"

#include <cmath>

#include "common/error.hpp"
#include "common/json_read.hpp"

namespace empc::expl {

nlohmann::json controller_to_json(const ExplicitController& c) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const TreeNode& n : c.nodes) {
    nlohmann::json row = {n.b, n.left, n.right, n.law};
    for (Eigen::Index i = 0; i < n.a.size(); ++i) row.push_back(n.a(i));
    nodes.push_back(std::move(row));
  }
  nlohmann::json laws = nlohmann::json::array();
  for (const ExplicitLaw& l : c.laws)
    laws.push_back({{"K", to_json(l.K)}, {"k", to_json_vector(l.k)}});
  return {{"theta_lb", to_json_vector(c.theta_lb)},
          {"theta_ub", to_json_vector(c.theta_ub)},
          {"nodes", std::move(nodes)},
          {"laws", std::move(laws)}};
}

ExplicitController controller_from_json(const nlohmann::json& j, const std::string& source) {
  const JsonReader r(j, source);
  ExplicitController c;
  c.theta_lb = r.vector("theta_lb");
  const int p = static_cast<int>(c.theta_lb.size());
  c.theta_ub = r.vector("theta_ub", p);
  const auto bad = [&](const std::string& key, const std::string& what) {
    return InputError(source + ": key '" + key + "': expected " + what);
  };
  if (p == 0 || !(c.theta_lb.array() <= c.theta_ub.array()).all())
    throw bad("theta_ub", "a non-empty box with theta_lb <= theta_ub");
  for (const JsonReader& l : r.array_of_objects("laws")) {
    ExplicitLaw law;
    law.K = l.matrix("K", -1, p);
    law.k = l.vector("k", static_cast<int>(law.K.rows()));
    c.laws.push_back(std::move(law));
  }
  if (!j.contains("nodes") || !j["nodes"].is_array() || j["nodes"].empty())
    throw bad("nodes", "a non-empty array of tree nodes");
  const auto& nodes = j["nodes"];
  const int count = static_cast<int>(nodes.size());
  for (int i = 0; i < count; ++i) {
    const std::string key = "nodes[" + std::to_string(i) + "]";
    const auto& row = nodes[static_cast<std::size_t>(i)];
    if (!row.is_array() || static_cast<int>(row.size()) != 4 + p)
      throw bad(key,
                "an array [b, left, right, law, a...] of " + std::to_string(4 + p) + " numbers");
    for (const auto& v : row)
      if (!v.is_number() || !std::isfinite(v.get<double>())) throw bad(key, "finite numbers");
    TreeNode n;
    n.b = row[0].get<double>();
    n.left = row[1].get<int>();
    n.right = row[2].get<int>();
    n.law = row[3].get<int>();
    n.a.resize(p);
    for (int k = 0; k < p; ++k) n.a(k) = row[static_cast<std::size_t>(4 + k)].get<double>();
    const bool leaf = n.left < 0 && n.right < 0;
    if (leaf ? (n.law < 0 || n.law >= static_cast<int>(c.laws.size()))
             : (n.left <= i || n.right <= i || n.left >= count || n.right >= count))
      throw bad(key, leaf ? "a leaf naming one of the laws" : "children after the node, in range");
    c.nodes.push_back(std::move(n));
  }
  return c;
}

}  // namespace empc::expl
