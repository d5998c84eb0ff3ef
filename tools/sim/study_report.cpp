// The study's tables: StudyResult as JSON, Markdown and CSV (tools/sim/study.hpp).
#include <cmath>
#include <cstdio>
#include <sstream>

#include "tools/sim/report_format.hpp"
#include "tools/sim/study.hpp"

namespace empc::sim {

namespace {

std::string signed_pct(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%+.1f %%", v);
  return b;
}

void table_markdown(std::ostringstream& o, const std::vector<SchemeRow>& rows) {
  o << "| scheme | e_p_im [bar] | vs FB | e_x_egr [-] | vs FB | smoke lambda<min [s] | "
       "p_im>max [s] | p_em>max [s] | min lambda | VGT excursion [%] | VGT open [s] | "
       "travel EGR [%] | travel VGT [%] | travel EGR [%/s] | travel VGT [%/s] | "
       "osc. EGR settled [%] | osc. VGT settled [%] | theta clamped | QP failed |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SchemeRow& r : rows) {
    const bool ref = r.scheme == "fb";
    o << "| " << r.title << " | " << fmt("%.4f", r.m.e_p_im_bar) << " | "
      << (ref ? "(reference)" : signed_pct(r.d_e_p_im_pct)) << " | " << fmt("%.4f", r.m.e_x_egr)
      << " | " << (ref ? "(reference)" : signed_pct(r.d_e_x_egr_pct)) << " | "
      << fmt("%.2f", r.m.smoke_s) << " | " << fmt("%.2f", r.m.p_im_over_s) << " | "
      << fmt("%.2f", r.m.p_em_over_s) << " | " << fmt("%.2f", r.m.lambda_min_seen) << " | "
      << fmt("%.1f", r.m.vgt_excursion_pct) << " | " << fmt("%.2f", r.m.vgt_open_s) << " | "
      << fmt("%.0f", r.m.travel_egr_pct) << " | " << fmt("%.0f", r.m.travel_vgt_pct) << " | "
      << fmt("%.1f", r.m.travel_egr_pct_per_s) << " | " << fmt("%.1f", r.m.travel_vgt_pct_per_s)
      << " | " << fmt("%.2f", r.m.osc_egr_pct) << " | " << fmt("%.2f", r.m.osc_vgt_pct) << " | "
      << r.m.theta_clamped << " | " << r.m.qp_failed << " |\n";
  }
}

nlohmann::json rows_json(const std::vector<SchemeRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const SchemeRow& r : rows) {
    nlohmann::json j = metrics_json(r.m);
    j["scheme"] = r.scheme;
    j["title"] = r.title;
    j["d_e_p_im_pct"] = std::isfinite(r.d_e_p_im_pct) ? nlohmann::json(r.d_e_p_im_pct) : nullptr;
    j["d_e_x_egr_pct"] = std::isfinite(r.d_e_x_egr_pct) ? nlohmann::json(r.d_e_x_egr_pct) : nullptr;
    a.push_back(j);
  }
  return a;
}

std::string rows_csv(const std::string& case_name, const std::vector<SchemeRow>& rows,
                     bool header) {
  std::string out;
  if (header)
    out +=
        "case,scheme,e_p_im_bar,d_e_p_im_pct,e_x_egr,d_e_x_egr_pct,smoke_s,p_im_over_s,"
        "p_em_over_s,lambda_min_seen,vgt_excursion_pct,vgt_open_s,travel_egr_pct,"
        "travel_vgt_pct,theta_clamped_samples,qp_failed_samples,travel_egr_pct_per_s,"
        "travel_vgt_pct_per_s,osc_egr_pct,osc_vgt_pct,e_x_egr_applied,egr_guard_s\n";
  char b[512];
  for (const SchemeRow& r : rows) {
    std::snprintf(b, sizeof b,
                  "\"%s\",%s,%.6f,%.3f,%.6f,%.3f,%.3f,%.3f,%.3f,%.4f,%.3f,%.3f,%.2f,"
                  "%.2f,%ld,%ld,%.3f,%.3f,%.4f,%.4f,%.6f,%.2f\n",
                  case_name.c_str(), r.scheme.c_str(), r.m.e_p_im_bar, r.d_e_p_im_pct, r.m.e_x_egr,
                  r.d_e_x_egr_pct, r.m.smoke_s, r.m.p_im_over_s, r.m.p_em_over_s,
                  r.m.lambda_min_seen, r.m.vgt_excursion_pct, r.m.vgt_open_s, r.m.travel_egr_pct,
                  r.m.travel_vgt_pct, r.m.theta_clamped, r.m.qp_failed, r.m.travel_egr_pct_per_s,
                  r.m.travel_vgt_pct_per_s, r.m.osc_egr_pct, r.m.osc_vgt_pct, r.m.e_x_egr_applied,
                  r.m.egr_guard_s);
    out += b;
  }
  return out;
}

nlohmann::json guard_json(const grids::EgrSmokeGuardSettings& g) {
  return {{"enabled", g.enabled},
          {"lambda_full", g.lambda_full},
          {"lambda_zero", g.lambda_zero},
          {"recover_per_s", g.recover_per_s}};
}

nlohmann::json ecu_json(const grids::EcuSettings& e) {
  return {{"smoke_limiter",
           {{"enabled", e.smoke_limiter.enabled}, {"lambda_min", e.smoke_limiter.lambda_min}}},
          {"measurement_filter",
           {{"tau_p_im_s", e.measurement_filter.tau_p_im_s},
            {"tau_x_egr_s", e.measurement_filter.tau_x_egr_s}}}};
}

// The ECU functions of the runs (smoke limiter: what it withheld; measurement filter) and what
// the EGR smoke guard did, one sentence each.
void limiter_markdown(std::ostringstream& o, const StudyResult& r) {
  const grids::SmokeLimiterSettings& sl = r.ecu.smoke_limiter;
  if (sl.enabled) {
    o << "\nSmoke limiter on (fuel at most what gives lambda_O = " << fmt("%.2f", sl.lambda_min)
      << " at the present charge): ";
    for (const SchemeRow& s : r.schemes)
      o << s.scheme << " fuel limited " << fmt("%.1f", s.m.fuel_limited_s) << " s, "
        << fmt("%.2f", s.m.fuel_deficit_pct) << " % of the fuel and "
        << fmt("%.2f", s.m.work_withheld_pct) << " % of the positive work withheld (at most "
        << fmt("%.0f", s.m.torque_withheld_max_Nm) << " Nm)"
        << (s.scheme == "mpc-ff" ? ".\n" : "; ");
  } else {
    o << "\nSmoke limiter: off (the engine gets the demanded fuel).\n";
  }
  const grids::MeasurementFilterSettings& mf = r.ecu.measurement_filter;
  if (mf.tau_p_im_s > 0 || mf.tau_x_egr_s > 0)
    o << "\nMeasurement filter: first-order low-pass, tau " << fmt("%.3f", mf.tau_p_im_s)
      << " s on p_im, " << fmt("%.3f", mf.tau_x_egr_s) << " s on x_egr.\n";
  else
    o << "\nMeasurement filter: none (the controllers get the measurement as it is).\n";
  const grids::EgrSmokeGuardSettings& g = r.egr_guard;
  if (!g.enabled) {
    o << "\nEGR smoke guard: off (the controllers get the map's x_egr set-point).\n";
    return;
  }
  o << "\nEGR smoke guard on: r_x_egr scaled from 1 at lambda " << fmt("%.2f", g.lambda_full)
    << " to 0 at " << fmt("%.2f", g.lambda_zero) << " of the expected lambda_O, rising at most "
    << fmt("%.2f", g.recover_per_s)
    << " per second. e_x_egr above is against the map's set-point; against the lowered one the "
       "controllers got: ";
  for (const SchemeRow& s : r.schemes)
    o << s.scheme << " " << fmt("%.4f", s.m.e_x_egr_applied) << " (lowered "
      << fmt("%.1f", s.m.egr_guard_s) << " s)" << (s.scheme == "mpc-ff" ? ".\n" : "; ");
}

void robustness_markdown(std::ostringstream& o, const std::vector<RobustCase>& cases) {
  o << "\n## Robustness\n\nControllers of the nominal grid on perturbed engines and with "
       "measurement noise. Travel per second and the oscillation left after settling (percent "
       "of the actuator's travel, where rho and r held still for 3 s) as in the main table.\n\n"
       "| case | scheme | e_p_im [bar] | vs FB | e_x_egr [-] | vs FB | smoke [s] | "
       "VGT excursion [%] | VGT open [s] | travel EGR [%/s] | travel VGT [%/s] | "
       "osc. EGR [%] | osc. VGT [%] |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const RobustCase& c : cases)
    for (const SchemeRow& r : c.schemes)
      o << "| " << c.name << " | " << r.scheme << " | " << fmt("%.4f", r.m.e_p_im_bar) << " | "
        << (r.scheme == "fb" ? "" : signed_pct(r.d_e_p_im_pct)) << " | " << fmt("%.4f", r.m.e_x_egr)
        << " | " << (r.scheme == "fb" ? "" : signed_pct(r.d_e_x_egr_pct)) << " | "
        << fmt("%.2f", r.m.smoke_s) << " | " << fmt("%.1f", r.m.vgt_excursion_pct) << " | "
        << fmt("%.2f", r.m.vgt_open_s) << " | " << fmt("%.1f", r.m.travel_egr_pct_per_s) << " | "
        << fmt("%.1f", r.m.travel_vgt_pct_per_s) << " | " << fmt("%.2f", r.m.osc_egr_pct) << " | "
        << fmt("%.2f", r.m.osc_vgt_pct) << " |\n";
}

}  // namespace

nlohmann::json StudyResult::to_json() const {
  nlohmann::json j = {{"scenario", scenario},
                      {"impl", impl},
                      {"ecu", ecu_json(ecu)},
                      {"egr_guard", guard_json(egr_guard)},
                      {"schemes", rows_json(schemes)},
                      {"paper_ordering", {{"p_im", ordering_p_im}, {"x_egr", ordering_x_egr}}},
                      {"files", files},
                      {"seconds", seconds}};
  if (!compare.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const CompareRow& r : compare)
      c.push_back({{"scheme", r.scheme},
                   {"p_im_bar", r.d.p_im_bar},
                   {"x_egr", r.d.x_egr},
                   {"u_egr_pct", r.d.u_egr_pct},
                   {"u_vgt_pct", r.d.u_vgt_pct},
                   {"max", r.d.max_any()},
                   {"same_inputs_du_pct", r.same_inputs_du_pct},
                   {"node",
                    {{"p_im_bar", r.node.p_im_bar},
                     {"x_egr", r.node.x_egr},
                     {"u_egr_pct", r.node.u_egr_pct},
                     {"u_vgt_pct", r.node.u_vgt_pct},
                     {"max", r.node.max_any()}}}});
    j["explicit_vs_online"] = c;
    j["compare_node"] = {{"n_e_rpm", node_rpm}, {"fuel_mg", node_mg}};
  }
  if (!smoke_floor.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const SmokeFloorRow& f : smoke_floor)
      c.push_back({{"rule", f.rule},
                   {"smoke_s", f.m.smoke_s},
                   {"lambda_min_seen", std::isfinite(f.m.lambda_min_seen)
                                           ? nlohmann::json(f.m.lambda_min_seen)
                                           : nlohmann::json()}});
    j["smoke_floor"] = c;
  }
  if (!robustness.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const RobustCase& r : robustness)
      c.push_back({{"case", r.name}, {"schemes", rows_json(r.schemes)}});
    j["robustness"] = c;
  }
  return j;
}

std::string StudyResult::markdown() const {
  std::ostringstream o;
  o << "# Closed-loop study: " << scenario << " (" << impl << " controllers)\n\n";
  o << "Mean absolute tracking errors as in the paper's Table 1, the change against FB MPC only, "
       "time beyond each engine limit, the largest VGT excursion from u_ss(rho), actuator "
       "travel.\n\n";
  table_markdown(o, schemes);
  o << "\nOn the fuelled samples only (a fuel cut empties the exhaust of burnt gas): ";
  for (const SchemeRow& r : schemes)
    o << r.scheme << " e_p_im " << fmt("%.4f", r.m.e_p_im_bar_fuelled) << " bar, e_x_egr "
      << fmt("%.4f", r.m.e_x_egr_fuelled) << (r.scheme == "mpc-ff" ? ".\n" : "; ");
  limiter_markdown(o, *this);
  o << "\nPaper's ordering (FF MPC + FB < LUT FF + FB < FB only): p_im "
    << (ordering_p_im ? "holds" : "does NOT hold") << ", x_egr "
    << (ordering_x_egr ? "holds" : "does NOT hold") << ".\n";
  if (!smoke_floor.empty()) {
    o << "\n## The smoke floor\n\nThe scenario with no controller: the EGR valve shut (the "
         "cylinders get only fresh air) and the VGT held by a fixed rule. The time below the "
         "smoke limit left here is the turbocharger's lag after tip-ins, which no air-path "
         "controller removes; only a smoke limiter on the fuel does.\n\n| rule | smoke [s] | "
         "min lambda |\n|---|---|---|\n";
    for (const SmokeFloorRow& f : smoke_floor)
      o << "| " << f.rule << " | " << fmt("%.1f", f.m.smoke_s) << " | "
        << fmt("%.2f", f.m.lambda_min_seen) << " |\n";
  }
  if (!compare.empty()) {
    o << "\n## Explicit against online\n\nLargest differences: between the two closed-loop "
         "trajectories on the scenario; between the commands when the other implementation gets "
         "the same inputs step by step (the laws' own difference, not amplified by the loop); "
         "between the two closed loops held at the grid node "
      << fmt("%.0f", node_rpm) << " rpm, " << fmt("%.1f", node_mg)
      << " mg with set-point steps (20 s; the goal is 1e-6).\n\n"
         "| scheme | p_im [bar] | x_egr [-] | u_egr [%] | u_vgt [%] | same inputs: u [%] | "
         "at the node: any |\n|---|---|---|---|---|---|---|\n";
    for (const CompareRow& r : compare)
      o << "| " << r.scheme << " | " << fmt("%.3g", r.d.p_im_bar) << " | " << fmt("%.3g", r.d.x_egr)
        << " | " << fmt("%.3g", r.d.u_egr_pct) << " | " << fmt("%.3g", r.d.u_vgt_pct) << " | "
        << fmt("%.3g", r.same_inputs_du_pct) << " | " << fmt("%.3g", r.node.max_any()) << " |\n";
  }
  if (!robustness.empty()) robustness_markdown(o, robustness);
  if (!files.empty()) {
    o << "\n## Files\n\n";
    for (const std::string& f : files) o << "- [" << f << "](" << f << ")\n";
  }
  return o.str();
}

std::string StudyResult::csv() const {
  std::string out = rows_csv("nominal", schemes, true);
  for (std::size_t c = 1; c < robustness.size(); ++c)
    out += rows_csv(robustness[c].name, robustness[c].schemes, false);
  return out;
}

}  // namespace empc::sim
