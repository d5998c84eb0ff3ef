#include "tools/sim/verdict.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/error.hpp"

namespace empc::sim {

namespace {

struct Row {
  double e_p = 0, e_x = 0, d_p = 0, d_x = 0, travel_egr = 0, travel_vgt = 0, smoke = 0;
};

double number(const nlohmann::json& j, const std::string& key, const VerdictInput& in,
              const std::string& where) {
  if (!j.contains(key) || !j[key].is_number())
    throw InputError(in.source + ": key '" + where + "." + key + "': expected a number");
  return j[key].get<double>();
}

// The scheme's row of a study ("fb", "lut-ff", "mpc-ff").
Row row(const VerdictInput& in, const std::string& scheme) {
  if (!in.study.contains("schemes") || !in.study["schemes"].is_array())
    throw InputError(in.source + ": key 'schemes': expected the study's scheme rows");
  for (const nlohmann::json& s : in.study["schemes"])
    if (s.value("scheme", std::string()) == scheme) {
      const std::string w = "schemes[" + scheme + "]";
      Row r;
      r.e_p = number(s, "e_p_im_bar", in, w);
      r.e_x = number(s, "e_x_egr", in, w);
      r.d_p = scheme == "fb" ? 0 : number(s, "d_e_p_im_pct", in, w);
      r.d_x = scheme == "fb" ? 0 : number(s, "d_e_x_egr_pct", in, w);
      r.travel_egr = number(s, "travel_egr_pct", in, w);
      r.travel_vgt = number(s, "travel_vgt_pct", in, w);
      r.smoke = number(s, "smoke_s", in, w);
      return r;
    }
  throw InputError(in.source + ": key 'schemes': no row of scheme '" + scheme + "'");
}

std::string f(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

const char* kSchemeNames[] = {"fb", "lut-ff", "mpc-ff"};

void check_candidate(const VerdictInput& c, const VerdictInput& ref, std::vector<GoalCheck>& out) {
  Row r[3], q[3];
  for (int i = 0; i < 3; ++i) r[i] = row(c, kSchemeNames[i]), q[i] = row(ref, kSchemeNames[i]);
  auto add = [&](std::string goal, std::string measured, bool met) {
    out.push_back({c.label, std::move(goal), std::move(measured), met});
  };
  const double dp = 100 * (r[0].e_p / q[0].e_p - 1), dx = 100 * (r[0].e_x / q[0].e_x - 1);
  add("FB only within 10 % of the reference (e_p_im, e_x_egr)",
      f("%+.1f %%", dp) + ", " + f("%+.1f %%", dx),
      dp <= kGoalFbWithinPct && dx <= kGoalFbWithinPct);
  add("LUT FF + FB <= -10 % / -19 % against FB only",
      f("%+.1f %%", r[1].d_p) + " / " + f("%+.1f %%", r[1].d_x),
      r[1].d_p <= kGoalLutGainP && r[1].d_x <= kGoalLutGainX);
  add("FF MPC + FB <= -16 % / -29 % and better than LUT FF on both",
      f("%+.1f %%", r[2].d_p) + " / " + f("%+.1f %%", r[2].d_x),
      r[2].d_p <= kGoalMpcGainP && r[2].d_x <= kGoalMpcGainX && r[2].e_p < r[1].e_p &&
          r[2].e_x < r[1].e_x);
  for (int i = 0; i < 3; ++i) {
    const double ge = r[i].travel_egr / q[i].travel_egr, gv = r[i].travel_vgt / q[i].travel_vgt;
    add(std::string(kSchemeNames[i]) + ": EGR and VGT travel <= 1.5 x the reference's",
        f("%.2f x", ge) + ", " + f("%.2f x", gv), ge <= kGoalTravelRatio && gv <= kGoalTravelRatio);
    add(std::string(kSchemeNames[i]) + ": <= 30 s below the smoke limit", f("%.1f s", r[i].smoke),
        r[i].smoke <= kGoalSmoke_s);
  }
}

std::string figures_table(const std::vector<VerdictInput>& all) {
  std::ostringstream o;
  o << "| controller | scheme | e_p_im [bar] | vs FB | e_x_egr | vs FB | travel EGR [%] | "
       "travel VGT [%] | smoke [s] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const VerdictInput& in : all)
    for (const char* s : kSchemeNames) {
      const Row r = row(in, s);
      const bool fb = std::string(s) == "fb";
      o << "| " << in.label << " | " << s << " | " << f("%.4f", r.e_p) << " | "
        << (fb ? "-" : f("%+.1f %%", r.d_p)) << " | " << f("%.4f", r.e_x) << " | "
        << (fb ? "-" : f("%+.1f %%", r.d_x)) << " | " << f("%.0f", r.travel_egr) << " | "
        << f("%.0f", r.travel_vgt) << " | " << f("%.1f", r.smoke) << " |\n";
    }
  return o.str();
}

}  // namespace

bool Verdict::all_met() const {
  for (const GoalCheck& c : checks)
    if (!c.met) return false;
  return !checks.empty();
}

nlohmann::json Verdict::to_json() const {
  nlohmann::json a = nlohmann::json::array();
  for (const GoalCheck& c : checks)
    a.push_back(
        {{"controller", c.label}, {"goal", c.goal}, {"measured", c.measured}, {"met", c.met}});
  return {{"checks", a}, {"all_met", all_met()}};
}

Verdict make_verdict(const std::vector<VerdictInput>& candidates, const VerdictInput& reference) {
  Verdict v;
  std::vector<VerdictInput> all = candidates;
  all.push_back(reference);
  for (const VerdictInput& c : candidates) check_candidate(c, reference, v.checks);
  std::ostringstream o;
  o << figures_table(all) << "\n| controller | goal | measured | met |\n|---|---|---|---|\n";
  for (const GoalCheck& c : v.checks)
    o << "| " << c.label << " | " << c.goal << " | " << c.measured << " | "
      << (c.met ? "yes" : "**no**") << " |\n";
  v.table = o.str();
  return v;
}

}  // namespace empc::sim
