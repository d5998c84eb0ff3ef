#include "explicit/controller_json.hpp"

#include <cmath>

#include "common/error.hpp"
#include "common/json_read.hpp"

namespace empc::expl {

namespace {

// A node's row: [b, left, right, law, a...], with the lattice after the law when the controller
// has lattices (entries without lattices keep the older, shorter rows).
int row_width(int p, bool lattices) {
  return 4 + (lattices ? 1 : 0) + p;
}

nlohmann::json lattice_to_json(const LatticeLeaf& leaf) {
  return {{"laws", leaf.laws}, {"terms", leaf.terms}};
}

// A lattice over 1..kMaxLatticeLaws distinct laws in range, nu non-empty term lists of masks
// naming only its laws.
LatticeLeaf lattice_from_json(const nlohmann::json& j, const std::string& key, int laws, int nu,
                              const std::string& source) {
  const auto bad = [&](const std::string& field, const std::string& what) {
    return InputError(source + ": key '" + key + "." + field + "': expected " + what);
  };
  LatticeLeaf leaf;
  if (!j.is_object() || !j.contains("laws") || !j["laws"].is_array())
    throw bad("laws", "an array of law indices");
  const int n = static_cast<int>(j["laws"].size());
  if (n < 1 || n > kMaxLatticeLaws)
    throw bad("laws", "1 to " + std::to_string(kMaxLatticeLaws) + " law indices");
  for (const auto& v : j["laws"]) {
    if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() >= laws)
      throw bad("laws", "law indices in [0, " + std::to_string(laws) + ")");
    leaf.laws.push_back(v.get<int>());
  }
  if (!j.contains("terms") || !j["terms"].is_array() || static_cast<int>(j["terms"].size()) != nu)
    throw bad("terms", "one list of masks per output (" + std::to_string(nu) + ")");
  const long full = (1L << n) - 1;
  for (const auto& t : j["terms"]) {
    if (!t.is_array() || t.empty()) throw bad("terms", "non-empty lists of masks");
    std::vector<std::uint16_t> masks;
    for (const auto& m : t) {
      if (!m.is_number_integer() || m.get<long>() < 1 || m.get<long>() > full)
        throw bad("terms", "masks in [1, " + std::to_string(full) + "] over its laws");
      masks.push_back(static_cast<std::uint16_t>(m.get<long>()));
    }
    leaf.terms.push_back(std::move(masks));
  }
  return leaf;
}

}  // namespace

nlohmann::json controller_to_json(const ExplicitController& c) {
  const bool lattices = !c.lattices.empty();
  nlohmann::json nodes = nlohmann::json::array();
  for (const TreeNode& n : c.nodes) {
    nlohmann::json row = {n.b, n.left, n.right, n.law};
    if (lattices) row.push_back(n.lattice);
    for (Eigen::Index i = 0; i < n.a.size(); ++i) row.push_back(n.a(i));
    nodes.push_back(std::move(row));
  }
  nlohmann::json laws = nlohmann::json::array();
  for (const ExplicitLaw& l : c.laws)
    laws.push_back({{"K", to_json(l.K)}, {"k", to_json_vector(l.k)}});
  nlohmann::json out = {{"theta_lb", to_json_vector(c.theta_lb)},
                        {"theta_ub", to_json_vector(c.theta_ub)},
                        {"nodes", std::move(nodes)},
                        {"laws", std::move(laws)}};
  if (lattices) {
    out["lattices"] = nlohmann::json::array();
    for (const LatticeLeaf& leaf : c.lattices) out["lattices"].push_back(lattice_to_json(leaf));
  }
  return out;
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
    if (!c.laws.empty() && law.k.size() != c.laws[0].k.size())
      throw bad("laws", "laws of one output count");
    c.laws.push_back(std::move(law));
  }
  const int laws = static_cast<int>(c.laws.size());
  if (j.contains("lattices")) {
    if (!j["lattices"].is_array() || j["lattices"].empty() || laws == 0)
      throw bad("lattices", "a non-empty array of lattice leaves over the laws");
    const int nu = static_cast<int>(c.laws[0].k.size());
    for (std::size_t i = 0; i < j["lattices"].size(); ++i)
      c.lattices.push_back(lattice_from_json(
          j["lattices"][i], "lattices[" + std::to_string(i) + "]", laws, nu, source));
  }
  if (!j.contains("nodes") || !j["nodes"].is_array() || j["nodes"].empty())
    throw bad("nodes", "a non-empty array of tree nodes");
  const auto& nodes = j["nodes"];
  const int count = static_cast<int>(nodes.size());
  const bool with_lattice = !c.lattices.empty();
  const int width = row_width(p, with_lattice), a0 = width - p;
  const int lattices = static_cast<int>(c.lattices.size());
  for (int i = 0; i < count; ++i) {
    const std::string key = "nodes[" + std::to_string(i) + "]";
    const auto& row = nodes[static_cast<std::size_t>(i)];
    if (!row.is_array() || static_cast<int>(row.size()) != width)
      throw bad(key, std::string("an array [b, left, right, law, ") +
                         (with_lattice ? "lattice, " : "") + "a...] of " + std::to_string(width) +
                         " numbers");
    for (const auto& v : row)
      if (!v.is_number() || !std::isfinite(v.get<double>())) throw bad(key, "finite numbers");
    TreeNode n;
    n.b = row[0].get<double>();
    n.left = row[1].get<int>();
    n.right = row[2].get<int>();
    n.law = row[3].get<int>();
    if (with_lattice) n.lattice = row[4].get<int>();
    n.a.resize(p);
    for (int k = 0; k < p; ++k) n.a(k) = row[static_cast<std::size_t>(a0 + k)].get<double>();
    const bool leaf = n.left < 0 && n.right < 0;
    const bool law_ok = n.law >= 0 && n.law < laws && n.lattice == -1;
    const bool lattice_ok = n.law == -1 && n.lattice >= 0 && n.lattice < lattices;
    if (leaf ? !(law_ok || lattice_ok)
             : (n.left <= i || n.right <= i || n.left >= count || n.right >= count ||
                n.lattice != -1))
      throw bad(key, leaf ? "a leaf naming one of the laws or one of the lattices"
                          : "children after the node, in range");
    c.nodes.push_back(std::move(n));
  }
  return c;
}

}  // namespace empc::expl
