#pragma once
// The FB and FF MPC as online controllers: the same condensed QP as the explicit build, solved
// at every step with the project's dense QP (mpqp/qp_dense.hpp). H and A do not depend on theta,
// so they are factorized once; each step only forms g = F theta and b + B theta and warm-starts
// from the previous step's active set. Use MpcDesign::unblocked() for the paper's N = 50 free
// moves, or the model's design for the blocking of the explicit build.
#include <Eigen/Dense>
#include <vector>

#include "explicit/formulate/mpc_mpqp.hpp"
#include "mpqp/qp_dense.hpp"

namespace empc::expl {

struct OnlineStep {
  mpqp::QpStatus status = mpqp::QpStatus::NumericalError;
  Eigen::Vector2d move = Eigen::Vector2d::Zero();  // du_0 (FB) or ut_0 (FF)
  Eigen::VectorXd z;                               // whole decision [moves; eps]
  double eps = 0;                                  // the slack of the state limits
  int iterations = 0;
  bool ok() const { return status == mpqp::QpStatus::Optimal; }
};

class OnlineMpc {
 public:
  OnlineMpc(MpcKind kind, const PointModel& model, const MpcDesign& design);

  // Solves the QP at theta (p = 8 for FB, 4 for FF), warm-started from the last solve.
  OnlineStep solve(const Eigen::VectorXd& theta);
  void reset_warm_start() { warm_.clear(); }

  // FB: u_k = ubar_(k-1) + du_0 from the signals (r the set-point, ubar_prev the modified
  // previous input). FF: u_ff = u_ss + ut_0 from the FF model state and the set-point.
  // `status` (optional) receives the step's result.
  Eigen::Vector2d fb_input(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev,
                           const Eigen::Vector2d& r, const Eigen::Vector2d& ubar_prev,
                           OnlineStep* status = nullptr);
  Eigen::Vector2d ff_input(const Eigen::Vector2d& x_ff, const Eigen::Vector2d& r,
                           OnlineStep* status = nullptr);

  const CondensedMpc& condensed() const { return mpc_; }
  const PointModel& model() const { return model_; }

 private:
  PointModel model_;
  CondensedMpc mpc_;
  mpqp::DenseQp qp_;
  std::vector<int> warm_;
};

}  // namespace empc::expl
