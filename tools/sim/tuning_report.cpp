// The tuning's result as JSON and Markdown, and the grid config with the tuned weights.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"
#include "tools/sim/tuning.hpp"

namespace empc::sim {

namespace {

nlohmann::json matrix_json(const Eigen::Matrix2d& m) {
  return nlohmann::json::array({{m(0, 0), m(0, 1)}, {m(1, 0), m(1, 1)}});
}

nlohmann::json weights_json(const grids::TuningWeights& w) {
  return {{"Q_e", matrix_json(w.Q_e)},
          {"R", matrix_json(w.R)},
          {"Q_ff", matrix_json(w.Q_ff)},
          {"R_ff", matrix_json(w.R_ff)}};
}

std::string diag_text(const Eigen::Matrix2d& m) {
  char b[64];
  std::snprintf(b, sizeof b, "(%.3g, %.3g)", m(0, 0), m(1, 1));
  return b;
}

nlohmann::json figures_json(const std::vector<ScenarioFigures>& fs) {
  nlohmann::json a = nlohmann::json::array();
  for (const ScenarioFigures& f : fs)
    a.push_back({{"scenario", f.scenario},
                 {"scheme", f.scheme},
                 {"cost", cost_json(f.cost)},
                 {"metrics", metrics_json(f.m)}});
  return a;
}

// The larger actuator's oscillation after settling, % of travel ("-" where nothing was judged).
std::string osc_text(const RunMetrics& m) {
  const double v = std::fmax(m.osc_egr_pct, m.osc_vgt_pct);
  if (std::isnan(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

void figures_table(std::ostringstream& o, const std::vector<ScenarioFigures>& before,
                   const std::vector<ScenarioFigures>& after) {
  o << "| scheme | scenario | J before | J after | e_p_im [bar] | e_x_egr | travel [%/s] | "
       "smoke [s] | oscillation [%] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < before.size() && i < after.size(); ++i) {
    const ScenarioFigures &b = before[i], &a = after[i];
    const double s = a.m.seconds > 0 ? a.m.seconds : 1, sb = b.m.seconds > 0 ? b.m.seconds : 1;
    char line[320];
    std::snprintf(line, sizeof line,
                  "| %s | %s | %.3f | %.3f | %.4f -> %.4f | %.4f -> %.4f | %.1f -> %.1f | "
                  "%.1f -> %.1f | ",
                  a.scheme.c_str(), a.scenario.c_str(), b.cost.total(), a.cost.total(),
                  b.m.e_p_im_bar, a.m.e_p_im_bar, b.m.e_x_egr, a.m.e_x_egr,
                  (b.m.travel_egr_pct + b.m.travel_vgt_pct) / sb,
                  (a.m.travel_egr_pct + a.m.travel_vgt_pct) / s, b.m.smoke_s, a.m.smoke_s);
    o << line << osc_text(b.m) << " -> " << osc_text(a.m) << " |\n";
  }
}

}  // namespace

nlohmann::json TuningResult::to_json() const {
  nlohmann::json st = nlohmann::json::array();
  for (const TuningStep& s : steps)
    st.push_back({{"phase", phase_name(s.phase)},
                  {"region", s.region},
                  {"name", s.name},
                  {"log10_multipliers", {s.move[0], s.move[1], s.move[2]}},
                  {"cost_before", s.cost_before},
                  {"cost_after", s.cost_after},
                  {"evals", s.evals},
                  {"kept", s.kept}});
  nlohmann::json regs = nlohmann::json::array();
  for (std::size_t i = 0; i < weights_after.size(); ++i)
    regs.push_back({{"region", i},
                    {"name", tuned.regions[i].name},
                    {"visited", bool(visited[i])},
                    {"before", weights_json(weights_before[i])},
                    {"after", weights_json(weights_after[i])}});
  nlohmann::json vars = nlohmann::json::array();
  for (const std::vector<ParameterScale>& v : variants) {
    nlohmann::json e = nlohmann::json::object();
    for (const ParameterScale& p : v) e[p.name] = p.factor;
    vars.push_back(e);
  }
  return {{"impl", impl},
          {"engine_variants", vars},
          {"steps", st},
          {"regions", regs},
          {"before", figures_json(before)},
          {"after", figures_json(after)},
          {"runs", runs},
          {"seconds", seconds}};
}

std::string TuningResult::markdown() const {
  std::ostringstream o;
  o << "## Weight tuning on the training set (" << impl << ", " << runs << " evaluations, "
    << static_cast<long>(seconds) << " s)\n\n";
  for (std::size_t k = 0; k < variants.size(); ++k) {
    o << (k == 0 ? "Engine variants in the training set (factors):" : ";") << " " << k + 1 << ":";
    for (const ParameterScale& p : variants[k]) {
      char f[32];
      std::snprintf(f, sizeof f, "%.3f", p.factor);
      o << " " << p.name << " " << f;
    }
  }
  if (!variants.empty()) o << ".\n\n";
  figures_table(o, before, after);
  o << "\n| phase | region | evals | J before | J after | kept | log10 multipliers (x_egr, "
       "R_egr, R_vgt) |\n|---|---|---|---|---|---|---|\n";
  for (const TuningStep& s : steps) {
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %s | %d | %.3f | %.3f | %s | (%.2f, %.2f, %.2f) |\n",
                  phase_name(s.phase), s.name.c_str(), s.evals, s.cost_before, s.cost_after,
                  s.kept ? "yes" : "no", s.move[0], s.move[1], s.move[2]);
    o << line;
  }
  o << "\n| region | visited | Q_e | R | Q_ff | R_ff |\n|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < weights_after.size(); ++i) {
    const grids::TuningWeights& w = weights_after[i];
    o << "| " << tuned.regions[i].name << " | " << (visited[i] ? "yes" : "no") << " | "
      << diag_text(w.Q_e) << " | " << diag_text(w.R) << " | " << diag_text(w.Q_ff) << " | "
      << diag_text(w.R_ff) << " |\n";
  }
  return o.str();
}

void write_tuned_config(const std::filesystem::path& in, const TuningResult& r,
                        const std::filesystem::path& out) {
  JsonReader reader = JsonReader::from_file(in);
  nlohmann::json doc = reader.doc();
  if (!doc.contains("tuning") || !doc["tuning"].contains("regions") ||
      !doc["tuning"]["regions"].is_array() ||
      doc["tuning"]["regions"].size() != r.tuned.regions.size())
    throw InputError(in.string() + ": key 'tuning.regions': expected the " +
                     std::to_string(r.tuned.regions.size()) + " regions of the tuned grid");
  for (std::size_t i = 0; i < r.tuned.regions.size(); ++i) {
    nlohmann::json& reg = doc["tuning"]["regions"][i];
    if (reg.value("name", std::string()) != r.tuned.regions[i].name)
      throw InputError(in.string() + ": key 'tuning.regions[" + std::to_string(i) +
                       "].name': expected '" + r.tuned.regions[i].name + "'");
    const grids::TuningWeights& w = r.tuned.regions[i].weights;
    reg["Q_e"] = matrix_json(w.Q_e);
    reg["R"] = matrix_json(w.R);
    reg["Q_ff"] = matrix_json(w.Q_ff);
    reg["R_ff"] = matrix_json(w.R_ff);
  }
  write_file_atomic(out, doc.dump(2) + "\n");
}

}  // namespace empc::sim
