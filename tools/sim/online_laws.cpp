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

Eigen::Vector2d OnlineCornerLaws::fb(std::size_t node, std::size_t slot,
                                     const Eigen::VectorXd& theta) {
  return solve(expl::MpcKind::Fb, node, slot, theta);
}

Eigen::Vector2d OnlineCornerLaws::ff(std::size_t node, std::size_t slot,
                                     const Eigen::VectorXd& theta) {
  return solve(expl::MpcKind::Ff, node, slot, theta);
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
