#include "explicit/formulate/theta_box.hpp"

namespace empc::expl {

bool ThetaBox::contains(const Eigen::VectorXd& theta, double tol) const {
  return theta.size() == lb.size() && (theta.array() >= lb.array() - tol).all() &&
         (theta.array() <= ub.array() + tol).all();
}

ThetaBox fb_theta_box(const PointModel& m) {
  const PhysicalRanges& r = m.ranges;
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(r.ubar_margin);
  ThetaBox box;
  box.lb.resize(8);
  box.ub.resize(8);
  box.lb << -r.dx_max, r.x_lo - r.r_hi, r.x_lo, m.u_min - margin;
  box.ub << r.dx_max, r.x_hi - r.r_lo, r.x_hi, m.u_max + margin;
  return box;
}

ThetaBox ff_theta_box(const PointModel& m) {
  const PhysicalRanges& r = m.ranges;
  ThetaBox box;
  box.lb.resize(4);
  box.ub.resize(4);
  box.lb << r.x_lo - m.x_ss, r.r_lo - m.x_ss;
  box.ub << r.x_hi - m.x_ss, r.r_hi - m.x_ss;
  return box;
}

Eigen::VectorXd fb_steady_theta(const PointModel& m) {
  Eigen::VectorXd t(8);
  t << Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), m.x_ss, m.u_ss;
  return t;
}

Eigen::VectorXd ff_steady_theta() {
  return Eigen::VectorXd::Zero(4);
}

Eigen::Vector2d dx_max_from_model(const PointModel& m) {
  const Eigen::Matrix2d AmI = m.A - Eigen::Matrix2d::Identity();
  // Largest |deviation| per coordinate over each box, measured from the steady state.
  const Eigen::Vector2d xdev =
      (m.ranges.x_hi - m.x_ss).cwiseAbs().cwiseMax((m.ranges.x_lo - m.x_ss).cwiseAbs());
  const Eigen::Vector2d udev =
      (m.u_max - m.u_ss).cwiseAbs().cwiseMax((m.u_min - m.u_ss).cwiseAbs());
  return AmI.cwiseAbs() * xdev + m.B.cwiseAbs() * udev;
}

}  // namespace empc::expl
