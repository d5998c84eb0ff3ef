#include "tools/sim/online_laws.hpp"

namespace empc::sim {

OnlineCornerLaws::OnlineCornerLaws(const OnlineGrid& grid, std::optional<expl::MpcDesign> design)
    : grid_(grid), design_(std::move(design)) {
  for (auto& v : qp_) v.resize(grid.models.size() * 2);
}

expl::OnlineMpc& OnlineCornerLaws::mpc(expl::MpcKind kind, std::size_t node, std::size_t slot) {
  const std::vector<expl::PointModel>& models = grid_.models.at(node);
  slot = std::min(slot, models.size() - 1);
  std::unique_ptr<expl::OnlineMpc>& p = qp_[kind == expl::MpcKind::Fb ? 0 : 1][node * 2 + slot];
  if (!p) {
    const expl::PointModel& m = models[slot];
    p = std::make_unique<expl::OnlineMpc>(kind, m, design_ ? *design_ : m.design);
  }
  return *p;
}

Eigen::Vector2d OnlineCornerLaws::solve(expl::MpcKind kind, std::size_t node, std::size_t slot,
                                        const Eigen::VectorXd& theta) {
  const expl::OnlineStep s = mpc(kind, node, slot).solve(theta);
  ++solves_;
  if (!s.ok()) {
    ++failures_;
    return Eigen::Vector2d::Zero();
  }
  return s.move;
}

void OnlineCornerLaws::moves(expl::MpcKind kind, const expl::Corners& corners,
                             expl::CornerMoves& move, expl::CornerLevels&) {
  for (std::size_t n = 0; n < corners.size(); ++n)
    if (corners[n].weight > 0)
      move[n] = solve(kind, corners[n].node, corners[n].variant, corners[n].theta_vector());
}

long OnlineCornerLaws::take_failures() {
  const long f = failures_;
  failures_ = 0;
  return f;
}

void OnlineCornerLaws::reset_warm_starts() {
  for (auto& v : qp_)
    for (auto& p : v)
      if (p) p->reset_warm_start();
}

}  // namespace empc::sim
