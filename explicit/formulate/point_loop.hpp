#pragma once
// A closed loop at one grid point with the point's own LPV model as the plant: the combination
// of DESIGN.md (ubar_(k-1) = u_(k-1) + u_ff,k - u_ff,(k-1), u_k = ubar_(k-1) + du_0) around any
// first-move law, online QP or explicit. It measures what move blocking costs (issue item 7)
// and checks integral action; the engine-in-the-loop simulation lives in tools/.
#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "explicit/formulate/point_model.hpp"

namespace empc::expl {

// First-move laws: du_0 of theta_fb, ut_0 of theta_ff. Return false when no move was found
// (the loop then holds the input and counts a failure).
using FirstMoveLaw = std::function<bool(const Eigen::VectorXd& theta, Eigen::Vector2d& move)>;

struct PointLoopScenario {
  std::vector<Eigen::Vector2d> r;  // set-point at every step (its length is the run's length)
  Eigen::Vector2d x0, u0;          // initial state and input (at rest: x0 is kept for 2 samples)
  // Additive plant disturbance per step (empty: none). A fuel step at a fixed operating point
  // enters the plant as w_k = B_fuel (fuel_k - fuel_ss), unknown to the controllers.
  std::vector<Eigen::Vector2d> w;
};

struct PointLoopResult {
  std::vector<Eigen::Vector2d> x, u, u_ff;  // x_k, u_k, u_ff,k for k = 0..K-1
  double tracking_cost = 0;  // sum_k e_k'Qe e_k + du_k'R du_k with the FB weights of the model
  int failures = 0;          // steps where a law returned false
};

// `plant` steps x_(k+1) = x_ss + A (x_k - x_ss) + B (u_k - u_ss) with its own matrices (pass a
// perturbed copy of the controller's model to test robustness of the integral action). `ff`
// empty: LUT FF, u_ff = controller.u_ss. Otherwise the FF MPC runs on its own model state
// x_ff, propagated with the controller's model from x0.
PointLoopResult run_point_loop(const PointModel& controller, const PointModel& plant,
                               const FirstMoveLaw& fb, const FirstMoveLaw& ff,
                               const PointLoopScenario& scenario);

}  // namespace empc::expl
