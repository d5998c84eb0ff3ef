#include "tools/cli/bench_runtime_lean_qp.hpp"

#include <stdexcept>

namespace empc::cli::benchrt {

LeanBlockedMpc::LeanBlockedMpc(expl::MpcKind kind, const expl::PointModel& model)
    : kind_(kind),
      model_(model),
      mpc_(expl::build_mpqp(kind, model, model.design)),
      qp_(mpc_.problem.H, mpc_.problem.A),
      theta_(mpc_.problem.p()),
      g_(mpc_.problem.n()),
      b_(mpc_.problem.m()) {
  const int expected = kind == expl::MpcKind::Fb ? 8 : 4;
  if (mpc_.problem.p() != expected)
    throw std::logic_error(std::string("LeanBlockedMpc: the ") + expl::to_string(kind) +
                           " MPC has " + std::to_string(mpc_.problem.p()) +
                           " parameters, expected " + std::to_string(expected));
  warm_.reserve(static_cast<std::size_t>(mpc_.problem.n()));
  res_.active.reserve(static_cast<std::size_t>(mpc_.problem.n()));
}

bool LeanBlockedMpc::solve(Eigen::Vector2d& move) {
  const mpqp::Problem& P = mpc_.problem;
  g_.noalias() = P.F * theta_;
  g_ += P.f;
  b_.noalias() = P.B * theta_;
  b_ += P.b;
  const auto t0 = std::chrono::steady_clock::now();
  const mpqp::QpStatus status = qp_.solve(g_, b_, warm_, ws_, res_);
  solve_ns_ =
      std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
  if (status != mpqp::QpStatus::Optimal) {
    warm_.clear();  // a failed step must not steer the next one (as expl::OnlineMpc)
    return false;
  }
  warm_ = res_.active;
  move = res_.z.head<2>();
  return true;
}

bool LeanBlockedMpc::fb_move(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev,
                             const Eigen::Vector2d& r, const Eigen::Vector2d& ubar_prev,
                             Eigen::Vector2d& move) {
  if (kind_ != expl::MpcKind::Fb) throw std::logic_error("LeanBlockedMpc::fb_move on an FF MPC");
  theta_.segment<2>(0) = x - x_prev;
  theta_.segment<2>(2) = x - r;
  theta_.segment<2>(4) = x_prev;
  theta_.segment<2>(6) = ubar_prev;
  return solve(move);
}

bool LeanBlockedMpc::ff_move(const Eigen::Vector2d& x_ff, const Eigen::Vector2d& r,
                             Eigen::Vector2d& move) {
  if (kind_ != expl::MpcKind::Ff) throw std::logic_error("LeanBlockedMpc::ff_move on an FB MPC");
  theta_.segment<2>(0) = x_ff - model_.x_ss;
  theta_.segment<2>(2) = r - model_.x_ss;
  return solve(move);
}

}  // namespace empc::cli::benchrt
