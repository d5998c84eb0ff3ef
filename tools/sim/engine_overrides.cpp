#include "tools/sim/engine_overrides.hpp"

#include <cmath>
#include <map>

#include "common/error.hpp"

namespace empc::sim {

namespace {

// The parameters of part-to-part variation: effective areas, efficiencies, volumes.
using Field = double engine::EngineParameters::*;
const std::map<std::string, Field>& fields() {
  static const std::map<std::string, Field> f = {
      {"A_vgtmax", &engine::EngineParameters::A_vgtmax},
      {"A_egrmax", &engine::EngineParameters::A_egrmax},
      {"eta_tmmax", &engine::EngineParameters::eta_tmmax},
      {"eta_cmax", &engine::EngineParameters::eta_cmax},
      {"V_im", &engine::EngineParameters::V_im},
      {"V_em", &engine::EngineParameters::V_em},
      {"J_t", &engine::EngineParameters::J_t},
      {"tau_degr", &engine::EngineParameters::tau_degr},  // actuator dead times
      {"tau_dvgt", &engine::EngineParameters::tau_dvgt},
  };
  return f;
}

}  // namespace

const std::vector<std::string>& scalable_parameters() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& [k, v] : fields()) n.push_back(k);
    return n;
  }();
  return names;
}

engine::EngineParameters scale_parameters(const engine::EngineParameters& p,
                                          const std::vector<ParameterScale>& scales) {
  engine::EngineParameters out = p;
  for (const ParameterScale& s : scales) {
    const auto it = fields().find(s.name);
    if (it == fields().end()) {
      std::string list;
      for (const std::string& n : scalable_parameters()) list += (list.empty() ? "" : ", ") + n;
      throw InputError("engine parameter scale: expected a parameter name among " + list +
                       ", got '" + s.name + "'");
    }
    if (!(std::isfinite(s.factor) && s.factor > 0))
      throw InputError("engine parameter scale '" + s.name +
                       "': expected a finite factor > 0, got " + std::to_string(s.factor));
    out.*(it->second) *= s.factor;
  }
  return out;
}

}  // namespace empc::sim
