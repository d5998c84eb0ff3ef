#pragma once
// The parameter boxes Theta of the two mpQPs, derived from the physical ranges of the engine
// (docs/theta_box.md). The explicit partition covers exactly this box; the runtime clamps onto it.
#include <Eigen/Dense>

#include "explicit/formulate/point_model.hpp"

namespace empc::expl {

struct ThetaBox {
  Eigen::VectorXd lb, ub;
  bool contains(const Eigen::VectorXd& theta, double tol = 0.0) const;
};

// theta_fb = [dx, e, x_prev, ubar_prev]:
//   dx in [-dx_max, dx_max], e in [x_lo - r_hi, x_hi - r_lo], x_prev in [x_lo, x_hi],
//   ubar_prev in [u_min - ubar_margin, u_max + ubar_margin].
ThetaBox fb_theta_box(const PointModel& model);
// theta_ff = [xt, rt]: xt in [x_lo - x_ss, x_hi - x_ss], rt in [r_lo - x_ss, r_hi - x_ss].
ThetaBox ff_theta_box(const PointModel& model);

// The steady state in each parameter space: theta_fb = [0, 0, x_ss, u_ss], theta_ff = 0 (with
// the set-point at the steady state). Both boxes must contain them; the builders check.
Eigen::VectorXd fb_steady_theta(const PointModel& model);
Eigen::VectorXd ff_steady_theta();

// A bound on the largest one-sample change of x implied by the point's own model over the
// physical ranges (interval arithmetic on x_k - x_(k-1) = (A - I)(x_(k-1) - x_ss) +
// B (u - u_ss), x_(k-1) in [x_lo, x_hi], u in [u_min, u_max]): a fallback for dx_max when no
// measured transients are at hand. Conservative, since it extrapolates the local model.
Eigen::Vector2d dx_max_from_model(const PointModel& model);

}  // namespace empc::expl
