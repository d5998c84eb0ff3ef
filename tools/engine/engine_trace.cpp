#include "tools/engine/engine_trace.hpp"

#include <cmath>
#include <cstdio>

#include "common/atomic_file.hpp"
#include "tools/engine/tolerances.hpp"
#include "tools/plot/plot.hpp"

namespace empc::engine {

std::vector<TraceRow> run_step(grids::Plant& plant, const StepSpec& spec) {
  plant.reset(spec.from);
  std::vector<TraceRow> rows;
  const long n = std::lround(spec.seconds / spec.dt_s);
  rows.reserve(static_cast<std::size_t>(n) + 1);
  rows.push_back({0, spec.from, plant.outputs()});
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * spec.dt_s;
    // The input held over (t, t + dt): the step starts at the first sample at or after at_s.
    const grids::PlantInputs& u = t + kRoundoffSlack < spec.at_s ? spec.from : spec.to;
    const grids::PlantOutputs y = plant.step(u, spec.dt_s);
    rows.push_back({static_cast<double>(k + 1) * spec.dt_s, u, y});
  }
  return rows;
}

std::string trace_csv(const std::vector<TraceRow>& rows) {
  std::string out =
      "t_s,n_e_rpm,u_delta_mg,u_egr_pct,u_vgt_pct,p_im_Pa,p_em_Pa,x_egr,W_c_kg_s,W_egr_kg_s,"
      "lambda_O,omega_t_rad_s,M_e_Nm\n";
  char buf[512];
  for (const TraceRow& r : rows) {
    std::snprintf(
        buf, sizeof buf, "%.4f,%.6g,%.6g,%.6g,%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
        r.t_s, r.u.n_e_rpm, r.u.u_delta_mg, r.u.u_egr_pct, r.u.u_vgt_pct, r.y.p_im_Pa, r.y.p_em_Pa,
        r.y.x_egr, r.y.W_c_kg_s, r.y.W_egr_kg_s, r.y.lambda_O, r.y.omega_t_rad_s, r.y.M_e_Nm);
    out += buf;
  }
  return out;
}

void write_trace_csv(const std::filesystem::path& path, const std::vector<TraceRow>& rows) {
  write_file_atomic(path, trace_csv(rows));
}

void plot_trace(const std::filesystem::path& png, const std::string& title,
                const std::vector<TraceRow>& rows) {
  std::vector<double> t;
  plot::Series egr{"u_egr [%]", {}, {}}, vgt{"u_vgt [%]", {}, {}};
  plot::Series pim{"p_im [kPa]", {}, {}}, pem{"p_em [kPa]", {}, {}};
  plot::Series wc{"W_c [kg/s]", {}, {}}, wegr{"W_egr [kg/s]", {}, {}};
  plot::Series xegr{"x_egr [-]", {}, {}};
  plot::Series wt{"omega_t [krad/s]", {}, {}}, me{"M_e [kNm]", {}, {}};
  for (const TraceRow& r : rows) {
    for (plot::Series* s : {&egr, &vgt, &pim, &pem, &wc, &wegr, &xegr, &wt, &me})
      s->x.push_back(r.t_s);
    egr.y.push_back(r.u.u_egr_pct);
    vgt.y.push_back(r.u.u_vgt_pct);
    pim.y.push_back(r.y.p_im_Pa / 1e3);
    pem.y.push_back(r.y.p_em_Pa / 1e3);
    wc.y.push_back(r.y.W_c_kg_s);
    wegr.y.push_back(r.y.W_egr_kg_s);
    xegr.y.push_back(r.y.x_egr);
    wt.y.push_back(r.y.omega_t_rad_s / 1e3);
    me.y.push_back(r.y.M_e_Nm / 1e3);
  }
  egr.style = vgt.style = "steps";
  // W_c on its own axis: its non-minimum-phase dip is a few percent of its level.
  const std::vector<plot::Panel> panels = {{"actuator commands", "t [s]", "%", {egr, vgt}},
                                           {"manifold pressures", "t [s]", "kPa", {pim, pem}},
                                           {"compressor flow (MAF)", "t [s]", "kg/s", {wc}},
                                           {"EGR flow", "t [s]", "kg/s", {wegr}},
                                           {"EGR rate", "t [s]", "-", {xegr}},
                                           {"turbo speed", "t [s]", "krad/s", {wt}},
                                           {"torque", "t [s]", "kNm", {me}}};
  plot::lines(png, title, panels, 1000, 200);
}

}  // namespace empc::engine
