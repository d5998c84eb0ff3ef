// The limit-cycle check's report: the per-node table (Markdown, JSON), the heat maps over the
// grid and the worst node's run.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/atomic_file.hpp"
#include "tools/plot/plot.hpp"
#include "tools/sim/limit_cycles.hpp"
#include "tools/sim/report_format.hpp"
#include "tools/sim/sim_plots.hpp"

namespace empc::sim {

namespace {

std::string node_name(const NodeCheck& c) {
  return "(" + std::to_string(c.i) + "," + std::to_string(c.j) + ")";
}

// The steps as taken: "+0.030 bar, -0.030 bar (x0.4), +0.015, left out".
std::string steps_text(const NodeCheck& c) {
  std::string s;
  for (const ReachableStep& st : c.steps) {
    if (!s.empty()) s += ", ";
    if (st.scale == 0) {
      s += "left out";
      continue;
    }
    const bool p_im = st.offset[0] != 0;
    s += fmt("%+.3f", p_im ? st.offset[0] : st.offset[1]) + (p_im ? " bar" : "");
    if (st.scale < 1) s += " (x" + fmt("%.2f", st.scale) + ")";
  }
  return s;
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

nlohmann::json node_json(const NodeCheck& c) {
  nlohmann::json steps = nlohmann::json::array(), segs = nlohmann::json::array();
  for (const ReachableStep& st : c.steps)
    steps.push_back({{"offset", {st.offset[0], st.offset[1]}}, {"scale", st.scale}});
  for (const Oscillation& s : c.segments)
    segs.push_back(
        {{"egr_pct", num(s.egr_pct)}, {"vgt_pct", num(s.vgt_pct)}, {"judged_s", s.judged_s}});
  return {{"i", c.i},
          {"j", c.j},
          {"n_e_rpm", c.n_e_rpm},
          {"fuel_mg", c.fuel_mg},
          {"steps", steps},
          {"segments", segs},
          {"egr_pct", c.egr_pct},
          {"vgt_pct", c.vgt_pct},
          {"travel_egr_pct_per_s", c.travel_egr_pct_per_s},
          {"travel_vgt_pct_per_s", c.travel_vgt_pct_per_s},
          {"oscillates", c.oscillates}};
}

// Both amplitudes over (speed, fuel); blank where a node is infeasible or was not checked.
void plot_heatmaps(const std::filesystem::path& png, const grids::Grid& grid,
                   const LimitCycleResult& r) {
  plot::Heatmap egr, vgt;
  for (plot::Heatmap* h : {&egr, &vgt}) {
    h->x = grid.n_e_rpm;
    h->y = grid.fuel_mg;
    h->z.assign(grid.n_e_rpm.size() * grid.fuel_mg.size(), NAN);
    h->xlabel = "engine speed [rpm]";
    h->ylabel = "fuel [mg/cycle]";
    h->zlabel = "amplitude [% of travel]";
  }
  egr.title = "EGR valve: oscillation after settling";
  vgt.title = "VGT: oscillation after settling";
  for (const NodeCheck& c : r.nodes) {
    const std::size_t k = static_cast<std::size_t>(c.j) * grid.n_e_rpm.size() + c.i;
    egr.z[k] = c.egr_pct;
    vgt.z[k] = c.vgt_pct;
  }
  plot::heatmaps(png,
                 "Limit-cycle check (explicit FB on the engine; threshold " +
                     fmt("%.2g", r.options.threshold_pct) + " % of travel)",
                 {egr, vgt});
}

}  // namespace

std::vector<const NodeCheck*> LimitCycleResult::oscillating() const {
  std::vector<const NodeCheck*> v;
  for (const NodeCheck& c : nodes)
    if (c.oscillates) v.push_back(&c);
  return v;
}

const NodeCheck* LimitCycleResult::worst() const {
  const NodeCheck* w = nullptr;
  for (const NodeCheck& c : nodes)
    if (!w || std::max(c.egr_pct, c.vgt_pct) > std::max(w->egr_pct, w->vgt_pct)) w = &c;
  return w;
}

nlohmann::json LimitCycleResult::to_json() const {
  nlohmann::json list = nlohmann::json::array(), all = nlohmann::json::array(), steps;
  for (const NodeCheck* c : oscillating()) list.push_back({c->i, c->j});
  for (const NodeCheck& c : nodes) all.push_back(node_json(c));
  for (const Eigen::Vector2d& s : options.steps) steps.push_back({s[0], s[1]});
  double egr = 0, vgt = 0;
  for (const NodeCheck& c : nodes) egr = std::max(egr, c.egr_pct), vgt = std::max(vgt, c.vgt_pct);
  const NodeCheck* w = worst();
  return {{"format", "empc-limit-cycles"},
          {"threshold_pct", options.threshold_pct},
          {"segment_s", options.segment_s},
          {"warmup_segments", options.warmup_segments},
          {"still_s", options.oscillation.still_s},
          {"window_s", options.oscillation.window_s},
          {"filter_tau_s", {options.filter.tau_p_im_s, options.filter.tau_x_egr_s}},
          {"steps", steps},
          {"feasible_nodes", feasible},
          {"checked_nodes", nodes.size()},
          {"oscillating_count", list.size()},
          {"oscillating_nodes", list},
          {"max_egr_pct", egr},
          {"max_vgt_pct", vgt},
          {"worst_node", w ? nlohmann::json({w->i, w->j}) : nlohmann::json()},
          {"nodes", all},
          {"files", files},
          {"seconds", seconds}};
}

std::string LimitCycleResult::markdown() const {
  std::ostringstream o;
  const auto osc = oscillating();
  o << "# Limit-cycle check\n\nEvery checked node held with the explicit FB controller on the "
       "engine model: "
    << fmt("%.0f", options.segment_s * (1 + std::max(0, options.warmup_segments)))
    << " s at the node's set-point (the first "
    << fmt("%.0f", options.segment_s * std::max(0, options.warmup_segments))
    << " s a warm-up from the engine's equilibrium at u_ss, not judged), then "
    << fmt("%.0f", options.segment_s)
    << " s at each set-point step (scaled to what the node can reach). Amplitude: half the "
       "peak-to-peak of the command about its "
    << fmt("%.1f", options.oscillation.window_s) << " s moving average, from "
    << fmt("%.0f", options.oscillation.still_s)
    << " s after each step, largest over the segments, in percent of the actuator's travel. A "
       "node oscillates above "
    << fmt("%.2g", options.threshold_pct) << " %. Measurement filter: "
    << (options.filter.tau_p_im_s > 0 || options.filter.tau_x_egr_s > 0
            ? "tau " + fmt("%.3f", options.filter.tau_p_im_s) + " s on p_im, " +
                  fmt("%.3f", options.filter.tau_x_egr_s) + " s on x_egr"
            : std::string("none"))
    << ".\n\n"
    << "**" << osc.size() << " of " << nodes.size() << " checked nodes oscillate** (" << feasible
    << " feasible nodes in the grid).";
  if (!osc.empty()) {
    o << " Oscillating:";
    for (const NodeCheck* c : osc) o << " " << node_name(*c);
  }
  o << "\n\n| node (i,j) | n_e [rpm] | fuel [mg] | steps | EGR amp. [%] | VGT amp. [%] | "
       "travel EGR [%/s] | travel VGT [%/s] | oscillates |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const NodeCheck& c : nodes)
    o << "| " << node_name(c) << " | " << fmt("%.0f", c.n_e_rpm) << " | " << fmt("%.1f", c.fuel_mg)
      << " | " << steps_text(c) << " | " << fmt("%.2f", c.egr_pct) << " | "
      << fmt("%.2f", c.vgt_pct) << " | " << fmt("%.1f", c.travel_egr_pct_per_s) << " | "
      << fmt("%.1f", c.travel_vgt_pct_per_s) << " | " << (c.oscillates ? "**yes**" : "no")
      << " |\n";
  if (!files.empty()) {
    o << "\n## Files\n\n";
    for (const std::string& f : files) o << "- [" << f << "](" << f << ")\n";
  }
  return o.str();
}

void write_limit_cycles(const std::filesystem::path& dir, const grids::Grid& grid,
                        LimitCycleResult& r, bool plots) {
  std::filesystem::create_directories(dir);
  r.files.clear();
  if (plots && !r.nodes.empty()) {
    plot_heatmaps(dir / "limit_cycles.png", grid, r);
    r.files.push_back("limit_cycles.png");
  }
  if (const NodeCheck* w = r.worst()) {
    write_file_atomic(dir / "limit_cycles_worst.csv", trace_csv(w->trace));
    r.files.push_back("limit_cycles_worst.csv");
    if (plots) {
      plot_trace(dir / "limit_cycles_worst.png", w->trace);
      r.files.push_back("limit_cycles_worst.png");
    }
  }
  r.files.push_back("limit_cycles.md");
  r.files.push_back("limit_cycles.json");
  write_file_atomic(dir / "limit_cycles.json", r.to_json().dump(2) + "\n");
  write_file_atomic(dir / "limit_cycles.md", r.markdown());
}

}  // namespace empc::sim
