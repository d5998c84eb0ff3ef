#include "tools/sim/sim_plots.hpp"

#include <functional>
#include <string>

#include "tools/plot/plot.hpp"

namespace empc::sim {

namespace {

using Getter = std::function<double(const TraceRow&)>;

// The samples up to `seconds`, thinned to at most ~6000 points per series (a gnuplot line of
// 90 000 points draws no better than one of 6000 at 1100 pixels).
plot::Series series(const Trace& t, const std::string& label, const Getter& y, double seconds) {
  plot::Series s;
  s.label = label;
  std::size_t n = t.rows.size();
  while (n > 0 && seconds > 0 && t.rows[n - 1].t_s > seconds) --n;
  const std::size_t stride = std::max<std::size_t>(1, n / 6000);
  for (std::size_t k = 0; k < n; k += stride) {
    s.x.push_back(t.rows[k].t_s);
    s.y.push_back(y(t.rows[k]));
  }
  return s;
}

const Getter p_im = [](const TraceRow& r) { return r.p_im_Pa * 1e-5; };
const Getter r_p_im = [](const TraceRow& r) { return r.r_p_im_Pa * 1e-5; };
const Getter x_egr = [](const TraceRow& r) { return r.x_egr; };
const Getter r_x_egr = [](const TraceRow& r) { return r.r_x_egr; };
const Getter u_egr = [](const TraceRow& r) { return r.u_egr_pct; };
const Getter u_vgt = [](const TraceRow& r) { return r.u_vgt_pct; };

}  // namespace

void plot_trace(const std::filesystem::path& png, const Trace& t, double seconds) {
  std::vector<plot::Panel> panels(5);
  panels[0] = {"intake manifold pressure",
               "t [s]",
               "p_im [bar]",
               {series(t, "p_im", p_im, seconds), series(t, "set-point", r_p_im, seconds)}};
  panels[1] = {"EGR fraction",
               "t [s]",
               "x_egr [-]",
               {series(t, "x_egr", x_egr, seconds), series(t, "set-point", r_x_egr, seconds)}};
  panels[2] = {"EGR valve",
               "t [s]",
               "u_egr [%]",
               {series(t, "u_egr", u_egr, seconds),
                series(
                    t, "u_ff,egr", [](const TraceRow& r) { return r.u_ff_egr_pct; }, seconds)}};
  panels[3] = {
      "VGT",
      "t [s]",
      "u_vgt [%]",
      {series(t, "u_vgt", u_vgt, seconds),
       series(
           t, "u_ff,vgt", [](const TraceRow& r) { return r.u_ff_vgt_pct; }, seconds),
       series(
           t, "u_ss,vgt(rho)", [](const TraceRow& r) { return r.u_ss_vgt_pct; }, seconds)}};
  panels[4] = {"operating point and smoke",
               "t [s]",
               "",
               {series(
                    t, "n_e / 10 [rpm]", [](const TraceRow& r) { return r.n_e_rpm / 10; }, seconds),
                series(
                    t, "fuel [mg]", [](const TraceRow& r) { return r.u_delta_mg; }, seconds),
                series(
                    t, "lambda_O x 10",
                    [](const TraceRow& r) { return 10 * std::min(r.lambda_O, 20.0); }, seconds)}};
  plot::lines(png, t.scenario + ": " + t.scheme + " (" + t.impl + ")", panels, 1100, 240);
}

void plot_overlay(const std::filesystem::path& tracking_png,
                  const std::filesystem::path& inputs_png, const std::vector<const Trace*>& traces,
                  double seconds) {
  if (traces.empty()) return;
  plot::Panel pp{"intake manifold pressure", "t [s]", "p_im [bar]", {}};
  plot::Panel px{"EGR fraction", "t [s]", "x_egr [-]", {}};
  plot::Panel pe{"EGR valve position", "t [s]", "u_egr [%]", {}};
  plot::Panel pv{"VGT position", "t [s]", "u_vgt [%]", {}};
  pp.series.push_back(series(*traces[0], "set-point", r_p_im, seconds));
  px.series.push_back(series(*traces[0], "set-point", r_x_egr, seconds));
  for (const Trace* t : traces) {
    pp.series.push_back(series(*t, t->scheme, p_im, seconds));
    px.series.push_back(series(*t, t->scheme, x_egr, seconds));
    pe.series.push_back(series(*t, t->scheme, u_egr, seconds));
    pv.series.push_back(series(*t, t->scheme, u_vgt, seconds));
  }
  const std::string title = traces[0]->scenario + " (" + traces[0]->impl + ")";
  plot::lines(tracking_png, title + ": p_im and x_egr, three schemes", {pp, px}, 1400, 360);
  plot::lines(inputs_png, title + ": EGR and VGT positions, three schemes", {pe, pv}, 1400, 360);
}

}  // namespace empc::sim
