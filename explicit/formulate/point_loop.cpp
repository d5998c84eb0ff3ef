#include "explicit/formulate/point_loop.hpp"

#include "explicit/formulate/mpc_mpqp.hpp"

namespace empc::expl {

namespace {

Eigen::Vector2d model_step(const PointModel& m, const Eigen::Vector2d& x,
                           const Eigen::Vector2d& u) {
  return m.x_ss + m.A * (x - m.x_ss) + m.B * (u - m.u_ss);
}

}  // namespace

PointLoopResult run_point_loop(const PointModel& ctl, const PointModel& plant,
                               const FirstMoveLaw& fb, const FirstMoveLaw& ff,
                               const PointLoopScenario& sc) {
  PointLoopResult out;
  Eigen::Vector2d x = sc.x0, x_prev = sc.x0, u_prev = sc.u0, x_ff = sc.x0;
  Eigen::Vector2d uff_prev = ff ? sc.u0 : ctl.u_ss;
  for (size_t k = 0; k < sc.r.size(); ++k) {
    const Eigen::Vector2d& r = sc.r[k];
    Eigen::Vector2d uff = ctl.u_ss;
    if (ff) {
      Eigen::Vector2d ut;
      if (ff(ff_theta(ctl, x_ff, r), ut))
        uff = ctl.u_ss + ut;
      else {
        uff = uff_prev;
        ++out.failures;
      }
    }
    const Eigen::Vector2d ubar = u_prev + uff - uff_prev;
    Eigen::Vector2d du;
    if (!fb(fb_theta(x, x_prev, r, ubar), du)) {
      du.setZero();
      ++out.failures;
    }
    const Eigen::Vector2d u = ubar + du;
    const Eigen::Vector2d e = x - r, step = u - u_prev;
    out.tracking_cost += e.dot(ctl.fb.Qe * e) + step.dot(ctl.fb.R * step);
    out.x.push_back(x);
    out.u.push_back(u);
    out.u_ff.push_back(uff);
    x_prev = x;
    x = model_step(plant, x, u);
    if (k < sc.w.size()) x += sc.w[k];
    if (ff) x_ff = model_step(ctl, x_ff, uff);
    u_prev = u;
    uff_prev = uff;
  }
  return out;
}

}  // namespace empc::expl
