#include "tools/cli/bench_runtime_online.hpp"

#include <algorithm>
#include <chrono>

#include "explicit/mpc_mpqp.hpp"
#include "grids/bilinear.hpp"
#include "grids/lpv.hpp"
#include "mpqp/qp_dense.hpp"

namespace empc::cli::benchrt {

namespace {

double ns_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::Vector2d vec(const double* v) {
  return Eigen::Vector2d(v[0], v[1]);
}

}  // namespace

// The runtime's rules (runtime/src/step.c): the first step has dx = 0; a changed mode (or the
// first step) takes the new feedforward as its own previous value; entering FF MPC mode starts
// the FF model at the measurement.
Eigen::Vector2d step_x_prev(const RuntimeStep& s) {
  return s.before.have_prev ? vec(s.before.x_prev) : Eigen::Vector2d(s.in.p_im, s.in.x_egr);
}

Eigen::Vector2d step_ubar(const RuntimeStep& s, const Eigen::Vector2d& u_ff) {
  const bool fresh = !s.before.have_prev || s.before.last_mode != s.in.mode;
  return vec(s.before.u_prev) + u_ff - (fresh ? u_ff : vec(s.before.u_ff_prev));
}

Eigen::Vector2d step_x_ff(const RuntimeStep& s) {
  const bool fresh = !s.before.have_prev || s.before.last_mode != EMPC_MODE_MPC_FF;
  return fresh ? Eigen::Vector2d(s.in.p_im, s.in.x_egr) : vec(s.before.x_ff);
}

OnlineSteps::OnlineSteps(const grids::Grid& grid, const expl::FormulationOptions& formulation)
    : grid_(grid), online_(sim::build_online_grid(grid, formulation)) {
  blocked_.resize(online_.models.size() * 4);
}

std::pair<int, int> OnlineSteps::node_slot(const empc_inputs& in) const {
  const grids::BilinearCell c =
      grids::bilinear_cell(grid_.n_e_rpm, grid_.fuel_mg, in.speed, in.fuel);
  const int corner = static_cast<int>(std::max_element(c.w.begin(), c.w.end()) - c.w.begin());
  const int i = c.i + (corner & 1), j = c.j + (corner >> 1);
  const int node = i * static_cast<int>(grid_.fuel_mg.size()) + j;
  const expl::GridNodeTables& t = online_.skeleton.nodes[static_cast<std::size_t>(node)];
  const int slots = static_cast<int>(online_.models[static_cast<std::size_t>(node)].size());
  const int slot = (in.x_egr >= t.x_egr_split && slots > 1) ? 1 : 0;
  return {node, slot};
}

LeanBlockedMpc& OnlineSteps::blocked(int node, int slot, expl::MpcKind kind) {
  auto& p = blocked_[static_cast<std::size_t>((node * 2 + slot) * 2 + static_cast<int>(kind))];
  if (!p)
    p = std::make_unique<LeanBlockedMpc>(
        kind, online_.models[static_cast<std::size_t>(node)][static_cast<std::size_t>(slot)]);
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
  const auto [node, slot] = node_slot(s.in);
  // The model at rho: the grid interpolated as the runtime blends its corners; weights, limits
  // and Theta ranges from the nearest node's tuning slot.
  const grids::LpvPoint at = grids::interpolate(grid_, s.in.speed, s.in.fuel);
  expl::PointModel m =
      online_.models[static_cast<std::size_t>(node)][static_cast<std::size_t>(slot)];
  m.A = at.A;
  m.B = at.B;
  m.x_ss = at.x_ss;
  m.u_ss = at.u_ss;
  if (at.C.rows() == m.C.rows() && at.d.size() == m.d.size()) {
    m.C = at.C;
    m.d = at.d;
  }
  const Eigen::Vector2d x(s.in.p_im, s.in.x_egr), rr(s.in.r_p_im, s.in.r_x_egr);
  const expl::MpcDesign paper = expl::MpcDesign::unblocked(50);
  try {
    Eigen::Vector2d u_ff = Eigen::Vector2d::Zero();
    bool ok = true;
    if (s.in.mode == EMPC_MODE_LUT_FF) u_ff = m.u_ss;
    if (s.in.mode == EMPC_MODE_MPC_FF) {
      const expl::CondensedMpc ff = expl::build_ff_mpqp(m, paper);
      const mpqp::DenseQp qp(ff.problem.H, ff.problem.A);
      const Eigen::VectorXd th = expl::ff_theta(m, step_x_ff(s), rr);
      const auto t0 = std::chrono::steady_clock::now();
      const mpqp::QpResult q =
          qp.solve(ff.problem.f + ff.problem.F * th, ff.problem.b + ff.problem.B * th, warm_ff_);
      r.solve_ns += ns_since(t0);
      ok = ok && q.status == mpqp::QpStatus::Optimal;
      if (ok) {
        warm_ff_ = q.active;
        r.ut0 = q.z.head<2>();
      } else {
        warm_ff_.clear();
      }
      u_ff = m.u_ss + r.ut0;
    }
    const expl::CondensedMpc fb = expl::build_fb_mpqp(m, paper);
    const mpqp::DenseQp qp(fb.problem.H, fb.problem.A);
    const Eigen::VectorXd th = expl::fb_theta(x, step_x_prev(s), rr, step_ubar(s, u_ff));
    const auto t0 = std::chrono::steady_clock::now();
    const mpqp::QpResult q =
        qp.solve(fb.problem.f + fb.problem.F * th, fb.problem.b + fb.problem.B * th, warm_fb_);
    r.solve_ns += ns_since(t0);
    const bool fb_ok = q.status == mpqp::QpStatus::Optimal;
    if (fb_ok) {
      warm_fb_ = q.active;
      r.du0 = q.z.head<2>();
    } else {
      warm_fb_.clear();
    }
    r.ok = ok && fb_ok;
  } catch (const std::exception& e) {
    if (build_failures_ == 0) first_failure_ = e.what();
    ++build_failures_;  // an interpolated model the formulation rejects (counted, reported)
    r.ok = false;
  }
  return r;
}

OnlineResult OnlineSteps::blocked_step(const RuntimeStep& s) {
  OnlineResult r;
  {
    // Condensing and factorizing are the blocked scheme's offline work: done before the clock
    // (the first time a node's QPs are needed).
    const auto [node, slot] = node_slot(s.in);
    blocked(node, slot, expl::MpcKind::Fb);
    if (s.in.mode == EMPC_MODE_MPC_FF) blocked(node, slot, expl::MpcKind::Ff);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto [node, slot] = node_slot(s.in);
  const Eigen::Vector2d x(s.in.p_im, s.in.x_egr), rr(s.in.r_p_im, s.in.r_x_egr);
  LeanBlockedMpc& fb = blocked(node, slot, expl::MpcKind::Fb);
  Eigen::Vector2d u_ff = Eigen::Vector2d::Zero();
  bool ok = true;
  if (s.in.mode == EMPC_MODE_LUT_FF) u_ff = fb.model().u_ss;
  if (s.in.mode == EMPC_MODE_MPC_FF) {
    LeanBlockedMpc& ff = blocked(node, slot, expl::MpcKind::Ff);
    ok = ff.ff_move(step_x_ff(s), rr, r.ut0);
    r.solve_ns += ff.last_solve_ns();
    u_ff = ff.model().u_ss + r.ut0;
  }
  const Eigen::Vector2d x_prev = step_x_prev(s), ubar = step_ubar(s, u_ff);
  const bool fb_ok = fb.fb_move(x, x_prev, rr, ubar, r.du0);
  r.solve_ns += fb.last_solve_ns();
  r.ok = ok && fb_ok;
  r.step_ns = ns_since(t0);
  return r;
}

}  // namespace empc::cli::benchrt
