#include "tools/cli/bench_runtime_online.hpp"

#include <algorithm>
#include <chrono>
#include <optional>

#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/verify/table_eval.hpp"
#include "grids/lpv.hpp"
#include "mpqp/qp_dense.hpp"

namespace empc::cli::benchrt {

namespace {

double ns_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
}

// The corner nearest rho: the largest bilinear weight (the first of equals).
std::size_t nearest(const expl::Corners& q) {
  std::size_t best = 0;
  for (std::size_t n = 1; n < q.size(); ++n)
    if (q[n].weight > q[best].weight) best = n;
  return best;
}

// What a law's QPs did in one step.
struct LawOutcome {
  bool ok = true;  // every QP solved
  double solve_ns = 0;
  Eigen::Vector2d du0 = Eigen::Vector2d::Zero(), ut0 = Eigen::Vector2d::Zero();
  void record(expl::MpcKind kind, const Eigen::Vector2d& move) {
    (kind == expl::MpcKind::Fb ? du0 : ut0) = move;
  }
};

// (a): the paper's MPC at rho. The model is the grid interpolated at rho (as the runtime blends
// its corners); weights, limits and Theta ranges are the nearest node's tuning slot's.
class PaperLaw : public expl::CornerLaws {
 public:
  PaperLaw(OnlineSteps& steps, const empc_inputs& in) : s_(steps), in_(in) {}
  void moves(expl::MpcKind kind, const expl::Corners& q, expl::CornerMoves& move,
             expl::CornerLevels&) override {
    const expl::PointModel& m = model(q[nearest(q)]);
    Eigen::VectorXd theta = q[nearest(q)].theta_vector();
    if (kind == expl::MpcKind::Ff) {  // theta_ff at rho's x_ss: the corners' weighted mean
      theta.setZero();
      for (const expl::CornerQuery& c : q) theta += c.weight * c.theta_vector();
    }
    const expl::MpcDesign paper = expl::MpcDesign::unblocked(50);
    const expl::CondensedMpc mpc =
        kind == expl::MpcKind::Fb ? expl::build_fb_mpqp(m, paper) : expl::build_ff_mpqp(m, paper);
    const mpqp::DenseQp qp(mpc.problem.H, mpc.problem.A);
    std::vector<int>& warm = s_.paper_warm(kind);
    const auto t0 = std::chrono::steady_clock::now();
    const mpqp::QpResult r = qp.solve(mpc.problem.f + mpc.problem.F * theta,
                                      mpc.problem.b + mpc.problem.B * theta, warm);
    outcome.solve_ns += ns_since(t0);
    Eigen::Vector2d first = Eigen::Vector2d::Zero();
    if (r.status == mpqp::QpStatus::Optimal) {
      warm = r.active;
      first = r.z.head<2>();
    } else {
      warm.clear();
      outcome.ok = false;
    }
    outcome.record(kind, first);
    move.fill(first);
  }
  LawOutcome outcome;

 private:
  const expl::PointModel& model(const expl::CornerQuery& near) {
    if (model_) return *model_;
    const auto& slots = s_.online().models.at(near.node);
    model_ = slots[std::min(near.variant, slots.size() - 1)];
    const grids::LpvPoint at = grids::interpolate(s_.grid(), in_.speed, in_.fuel);
    model_->A = at.A;
    model_->B = at.B;
    model_->x_ss = at.x_ss;
    model_->u_ss = at.u_ss;
    if (at.C.rows() == model_->C.rows() && at.d.size() == model_->d.size()) {
      model_->C = at.C;
      model_->d = at.d;
    }
    return *model_;
  }

  OnlineSteps& s_;
  const empc_inputs& in_;
  std::optional<expl::PointModel> model_;
};

// (b): the nearest corner's own blocked QP, in the variant the step chose.
class BlockedLaw : public expl::CornerLaws {
 public:
  explicit BlockedLaw(OnlineSteps& steps) : s_(steps) {}
  void moves(expl::MpcKind kind, const expl::Corners& q, expl::CornerMoves& move,
             expl::CornerLevels&) override {
    const expl::CornerQuery& near = q[nearest(q)];
    LeanBlockedMpc& mpc = s_.blocked(near.node, near.variant, kind);
    Eigen::Vector2d first = Eigen::Vector2d::Zero();
    outcome.ok = mpc.move_at(near.theta, first) && outcome.ok;
    outcome.solve_ns += mpc.last_solve_ns();
    outcome.record(kind, first);
    move.fill(first);
  }
  LawOutcome outcome;

 private:
  OnlineSteps& s_;
};

}  // namespace

OnlineSteps::OnlineSteps(const grids::Grid& grid, const expl::FormulationOptions& formulation)
    : grid_(grid), online_(sim::build_online_grid(grid, formulation)) {
  blocked_.resize(online_.models.size() * 4);
}

LeanBlockedMpc& OnlineSteps::blocked(std::size_t node, std::size_t slot, expl::MpcKind kind) {
  const std::vector<expl::PointModel>& models = online_.models.at(node);
  slot = std::min(slot, models.size() - 1);  // a node with one variant serves both slots
  auto& p = blocked_[(node * 2 + slot) * 2 + (kind == expl::MpcKind::Fb ? 0 : 1)];
  if (!p) p = std::make_unique<LeanBlockedMpc>(kind, models[slot]);
  return *p;
}

void OnlineSteps::reset_warm_starts() {
  for (auto& mpc : blocked_)
    if (mpc) mpc->reset_warm_start();
  warm_fb_.clear();
  warm_ff_.clear();
}

std::pair<long, long> OnlineSteps::blocked_routes() const {
  std::pair<long, long> r{0, 0};
  for (const auto& mpc : blocked_)
    if (mpc) r.first += mpc->warm_accepted(), r.second += mpc->dense_solves();
  return r;
}

OnlineResult OnlineSteps::paper_step(const RuntimeStep& s) {
  OnlineResult r;
  PaperLaw law(*this, s.in);
  empc_ctrl c = s.before;
  empc_outputs out;
  try {
    r.ok = expl::step_with_laws(c, s.in, out, law) == EMPC_OK && law.outcome.ok;
  } catch (const std::exception& e) {
    if (build_failures_ == 0) first_failure_ = e.what();
    ++build_failures_;  // an interpolated model the formulation rejects (counted, reported)
    r.ok = false;
  }
  r.solve_ns = law.outcome.solve_ns;
  r.du0 = law.outcome.du0;
  r.ut0 = law.outcome.ut0;
  return r;
}

// A node's QPs are condensed and factorized the first time the node is met (the blocked
// scheme's offline work): the callers run an untimed pass over the same steps first.
OnlineResult OnlineSteps::blocked_step(const RuntimeStep& s) {
  OnlineResult r;
  BlockedLaw law(*this);
  empc_ctrl c = s.before;
  empc_outputs out;
  const auto t0 = std::chrono::steady_clock::now();
  const empc_status status = expl::step_with_laws(c, s.in, out, law);
  r.step_ns = ns_since(t0);
  r.ok = status == EMPC_OK && law.outcome.ok;
  r.solve_ns = law.outcome.solve_ns;
  r.du0 = law.outcome.du0;
  r.ut0 = law.outcome.ut0;
  return r;
}

}  // namespace empc::cli::benchrt
