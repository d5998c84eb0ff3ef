#include "explicit/formulate/online_mpc.hpp"

#include <stdexcept>

namespace empc::expl {

OnlineMpc::OnlineMpc(MpcKind kind, const PointModel& model, const MpcDesign& design)
    : model_(model), mpc_(build_mpqp(kind, model, design)), qp_(mpc_.problem.H, mpc_.problem.A) {}

OnlineStep OnlineMpc::solve(const Eigen::VectorXd& theta) {
  const mpqp::Problem& P = mpc_.problem;
  if (theta.size() != P.p())
    throw std::invalid_argument("OnlineMpc::solve: theta has " + std::to_string(theta.size()) +
                                " entries, the " + to_string(mpc_.kind) + " MPC needs " +
                                std::to_string(P.p()));
  const mpqp::QpResult res = qp_.solve(P.f + P.F * theta, P.b + P.B * theta, warm_);
  OnlineStep out;
  out.status = res.status;
  out.iterations = res.iterations;
  if (res.status == mpqp::QpStatus::Optimal) {
    out.z = res.z;
    out.move = mpc_.first_move(res.z);
    out.eps = res.z(mpc_.slack_index());
    warm_ = res.active;
  } else {
    warm_.clear();  // a failed step must not steer the next one
  }
  return out;
}

Eigen::Vector2d OnlineMpc::fb_input(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev,
                                    const Eigen::Vector2d& r, const Eigen::Vector2d& ubar_prev,
                                    OnlineStep* status) {
  if (mpc_.kind != MpcKind::Fb) throw std::logic_error("OnlineMpc::fb_input on an FF MPC");
  OnlineStep s = solve(fb_theta(x, x_prev, r, ubar_prev));
  if (status) *status = s;
  return ubar_prev + s.move;
}

Eigen::Vector2d OnlineMpc::ff_input(const Eigen::Vector2d& x_ff, const Eigen::Vector2d& r,
                                    OnlineStep* status) {
  if (mpc_.kind != MpcKind::Ff) throw std::logic_error("OnlineMpc::ff_input on an FB MPC");
  OnlineStep s = solve(ff_theta(model_, x_ff, r));
  if (status) *status = s;
  return model_.u_ss + s.move;
}

}  // namespace empc::expl
