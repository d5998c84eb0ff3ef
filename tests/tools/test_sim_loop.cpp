// The closed loop on the engine model: integral action of the online FB MPC, explicit (the C
// runtime on a blob) against online (the QPs) on the same step semantics.
#include <gtest/gtest.h>

#include <cmath>

#include "explicit/blob/blob_writer.hpp"
#include "explicit/formulate/point_loop.hpp"
#include "grids/lpv.hpp"
#include "sim_test_support.hpp"
#include "tools/engine/engine_plant.hpp"
#include "tools/sim/closed_loop.hpp"
#include "tools/sim/metrics.hpp"

namespace s = empc::sim;

namespace {

const s::OnlineGrid& online_grid() {
  static const s::OnlineGrid g = s::build_online_grid(s::test::real_grid());
  return g;
}

// Three move blocks (1, 2, 4 steps, then held). With the shipped one-block design, and with two
// blocks, the loop on the engine (actuator dead times the model lacks) does not settle at this
// node after the step: it limit-cycles (docs/compile.md, the closed-loop cost of blocking).
const s::OnlineGrid& online_grid_three_blocks() {
  static const s::OnlineGrid g = [] {
    empc::expl::FormulationOptions o;
    o.design.blocking.lengths = {1, 2, 4};
    return s::build_online_grid(s::test::real_grid(), o);
  }();
  return g;
}

s::Trace run(s::LoopController& c, s::Scheme scheme, const s::Scenario& sc) {
  auto plant = empc::engine::EnginePlant::from_file();
  return s::run_closed_loop(s::test::real_grid(), *plant, c, scheme, sc);
}

// Mean |e| over samples [from, to) of a trace.
Eigen::Vector2d mean_error(const s::Trace& t, std::size_t from, std::size_t to) {
  Eigen::Vector2d e = Eigen::Vector2d::Zero();
  for (std::size_t k = from; k < to; ++k)
    e += Eigen::Vector2d(std::abs(t.rows[k].p_im_Pa - t.rows[k].r_p_im_Pa) * 1e-5,
                         std::abs(t.rows[k].x_egr - t.rows[k].r_x_egr));
  return e / static_cast<double>(to - from);
}

}  // namespace

TEST(SimLoop, OnlineFbRemovesTheSteadyErrorOfASetPointStep) {
  // At a grid node the set-point steps by -0.05 bar p_im and -0.02 x_egr; with the integral
  // action of the rate-based FB MPC the error must vanish, though the LPV model is only an
  // approximation of the engine (no actuator dead times, for one). The node is one where the
  // shipped tuning gives a stable loop on the engine (2000 rpm, 202 mg: the VGT mid-range).
  const empc::grids::GridPoint& p = s::test::real_grid().at(8, 8);
  ASSERT_TRUE(p.feasible);
  ASSERT_GT(p.r[1], 0.05) << "the test needs EGR at this point to step x_egr down";
  ASSERT_GT(p.u_ss[1], p.u_min[1] + 20) << "the test needs VGT authority at this point";
  // 50 s before and after the step: the tuned weights (docs/tuning.md) move the EGR valve gently
  // (the retune with the full-load holds raised its rate weight 7.9 times), so p_im, pulled
  // 0.05 bar below its new set-point by the step, comes back with a time constant of about 15 s
  // and the integral action takes about 40 s to remove the last millibars
  const s::Scenario sc = s::node_scenario(p.n_e_rpm, p.fuel_mg, 100, {{-0.05, -0.02}});
  auto ctrl = s::make_online_controller(online_grid_three_blocks(), s::Impl::Online);
  const s::Trace t = run(*ctrl, s::Scheme::Fb, sc);
  ASSERT_EQ(t.rows.size(), sc.size());
  const std::size_t half = sc.size() / 2;
  // right after the step the error is the step itself (the test can fail) ...
  EXPECT_GT(std::abs(t.rows[half + 1].p_im_Pa - t.rows[half + 1].r_p_im_Pa) * 1e-5, 0.04);
  EXPECT_GT(std::abs(t.rows[half + 1].x_egr - t.rows[half + 1].r_x_egr), 0.015);
  // ... before it, at the node's steady state, and at the end it is gone
  for (std::size_t end : {half, sc.size()}) {
    const Eigen::Vector2d e = mean_error(t, end - 50, end);
    EXPECT_LT(e[0], 2e-3) << "p_im error in the last second before sample " << end;
    EXPECT_LT(e[1], 1e-3) << "x_egr error in the last second before sample " << end;
  }
  const s::RunMetrics m = s::run_metrics(t, s::EngineLimits{}, sc.dt_s);
  EXPECT_EQ(m.qp_failed, 0);
}

TEST(SimLoop, ExplicitRuntimeAndOnlineAgreeOnTheSameLaws) {
  // The two implementations share the step (clamping, variants, blend, combination, FF model)
  // and differ only by where each corner's first move comes from: the blob's tree or the QP.
  // On a grid whose points have no state limits and input limits far away, every QP is
  // unconstrained, so the law -H^-1 (f + F theta) of a one-leaf table is the exact explicit MPC
  // everywhere; a float64 blob of it on the C runtime must then give the online trajectory to
  // 1e-6, on a node and inside a cell, for every scheme. (That the compiled partitions equal
  // the QP is empc verify's job.)
  empc::grids::Grid grid = s::test::real_grid();
  for (empc::grids::GridPoint& p : grid.points) {
    p.u_min = Eigen::Vector2d::Constant(-1000);
    p.u_max = Eigen::Vector2d::Constant(1000);
    p.C = Eigen::MatrixXd::Zero(0, 2);
    p.d = Eigen::VectorXd::Zero(0);
  }
  const s::OnlineGrid g = s::build_online_grid(grid);
  const std::vector<std::uint8_t> blob =
      empc::expl::write_blob(s::test::unconstrained_table(g), empc::expl::BlobScalar::Float64);
  const empc::grids::GridPoint& p = grid.at(5, 2);
  const empc::grids::GridPoint& q = grid.at(6, 3);
  ASSERT_TRUE(p.feasible && q.feasible);
  const std::vector<Eigen::Vector2d> offsets = {{-0.03, 0.0}, {-0.03, -0.01}};
  for (const s::Scenario& sc : {s::node_scenario(p.n_e_rpm, p.fuel_mg, 6, offsets),
                                s::node_scenario(0.6 * p.n_e_rpm + 0.4 * q.n_e_rpm,
                                                 0.3 * p.fuel_mg + 0.7 * q.fuel_mg, 6, offsets)}) {
    for (s::Scheme scheme : {s::Scheme::Fb, s::Scheme::LutFf, s::Scheme::MpcFf}) {
      auto ex = s::make_explicit_controller(blob, "test blob");
      auto on = s::make_online_controller(g, s::Impl::Online);
      auto plant_a = empc::engine::EnginePlant::from_file();
      auto plant_b = empc::engine::EnginePlant::from_file();
      const s::Trace a = s::run_closed_loop(grid, *plant_a, *ex, scheme, sc);
      const s::Trace b = s::run_closed_loop(grid, *plant_b, *on, scheme, sc);
      const s::TraceDifference d = s::trace_difference(a, b);
      SCOPED_TRACE(std::string(s::scheme_name(scheme)) + " at " + std::to_string(sc.n_e_rpm[0]) +
                   " rpm, " + std::to_string(sc.fuel_mg[0]) + " mg");
      EXPECT_LT(d.max_any(), 1e-6) << "p_im " << d.p_im_bar << " x_egr " << d.x_egr << " u_egr "
                                   << d.u_egr_pct << " u_vgt " << d.u_vgt_pct;
      // the runs did something: the commands moved
      const s::RunMetrics m = s::run_metrics(a, s::EngineLimits{}, sc.dt_s);
      EXPECT_GT(m.travel_egr_pct + m.travel_vgt_pct, 1.0);
      for (const s::TraceRow& r : b.rows) ASSERT_EQ(r.status & s::kSimQpFailed, 0u);
    }
  }
}

TEST(SimLoop, OnlineSkeletonCarriesTheGridNodesAndBoxes) {
  const s::OnlineGrid& g = online_grid();
  const empc::grids::Grid& grid = s::test::real_grid();
  ASSERT_EQ(g.skeleton.nodes.size(), grid.points.size());
  for (std::size_t n = 0; n < grid.points.size(); ++n) {
    const auto& node = g.skeleton.nodes[n];
    EXPECT_EQ(node.x_ss, grid.points[n].x_ss);
    EXPECT_EQ(node.fb.size(), std::min<std::size_t>(2, grid.points[n].tuning.size()));
    // the steady state lies in every box (the runtime would clamp otherwise)
    for (std::size_t sl = 0; sl < node.fb.size(); ++sl) {
      Eigen::VectorXd th(8);
      th << 0, 0, 0, 0, node.x_ss, node.u_ss;
      EXPECT_TRUE((th.array() >= node.fb[sl].theta_lb.array()).all() &&
                  (th.array() <= node.fb[sl].theta_ub.array()).all());
    }
    if (grid.points[n].tuning.size() == 2) {
      // slot 1 is the upper x_egr region
      const auto& t = grid.points[n].tuning;
      EXPECT_DOUBLE_EQ(node.x_egr_split, std::max(t[0].x_egr_lo, t[1].x_egr_lo));
    }
  }
}

namespace {

// The LPV model of one grid node as the plant: x_(k+1) = x_ss + A (x_k - x_ss) + B (u_k - u_ss).
class LpvNodePlant : public empc::grids::Plant {
 public:
  explicit LpvNodePlant(const empc::expl::PointModel& m) : m_(m), x_(m.x_ss) {}
  void reset(const empc::grids::PlantInputs&) override { x_ = m_.x_ss; }
  empc::grids::PlantOutputs step(const empc::grids::PlantInputs& u, double) override {
    x_ = m_.x_ss + m_.A * (x_ - m_.x_ss) +
         m_.B * (Eigen::Vector2d(u.u_egr_pct, u.u_vgt_pct) - m_.u_ss);
    return outputs();
  }
  empc::grids::PlantOutputs outputs() const override {
    empc::grids::PlantOutputs y;
    y.p_im_Pa = x_[0] * 1e5;
    y.x_egr = x_[1];
    y.lambda_O = 2;
    return y;
  }
  std::unique_ptr<empc::grids::Plant> clone() const override {
    return std::make_unique<LpvNodePlant>(*this);
  }

 private:
  empc::expl::PointModel m_;
  Eigen::Vector2d x_;
};

}  // namespace

TEST(SimLoop, OnANodesOwnModelTheLoopIsThePointLoopOfExplicit) {
  // Independent reference: explicit/formulate/point_loop.cpp runs the paper's combination around
  // the same QP on the node's LPV model. The closed loop here (set-points from the grid, units,
  // timing, the runtime's step semantics in the online controller) must give the same trajectory,
  // FB only and with the LUT feedforward (constant u_ss at a node), and track without error.
  const s::OnlineGrid& g = online_grid();
  const int i = 8, j = 8;
  const std::size_t node = static_cast<std::size_t>(i * empc::grids::kFuels + j);
  const empc::grids::GridPoint& p = s::test::real_grid().at(i, j);
  ASSERT_TRUE(p.feasible);
  const empc::expl::PointModel& m = g.models[node][0];
  ASSERT_LT(p.x_ss[1] + 0.01,
            g.skeleton.nodes[node].x_egr_split > 1 ? 2.0 : g.skeleton.nodes[node].x_egr_split)
      << "the node must stay in its first variant for this comparison";
  const s::Scenario sc = s::node_scenario(p.n_e_rpm, p.fuel_mg, 60, {{-0.05, 0.0}, {-0.05, -0.01}});
  for (s::Scheme scheme : {s::Scheme::Fb, s::Scheme::LutFf}) {
    LpvNodePlant plant(m);
    auto ctrl = s::make_online_controller(g, s::Impl::Online);
    const s::Trace t = s::run_closed_loop(s::test::real_grid(), plant, *ctrl, scheme, sc);

    empc::expl::OnlineMpc qp(empc::expl::MpcKind::Fb, m, m.design);
    empc::expl::PointLoopScenario ps;
    for (std::size_t k = 0; k < sc.size(); ++k) ps.r.push_back(p.r + sc.r_offset[k]);
    ps.x0 = m.x_ss;
    ps.u0 = m.u_ss;
    const empc::expl::PointLoopResult ref = empc::expl::run_point_loop(
        m, m,
        [&](const Eigen::VectorXd& th, Eigen::Vector2d& du) {
          const auto st = qp.solve(th);
          du = st.move;
          return st.ok();
        },
        {}, ps);
    ASSERT_EQ(ref.failures, 0);
    double dx = 0, du = 0;
    for (std::size_t k = 0; k < sc.size(); ++k) {
      dx = std::max(dx, std::abs(t.rows[k].p_im_Pa * 1e-5 - ref.x[k][0]) +
                            std::abs(t.rows[k].x_egr - ref.x[k][1]));
      du = std::max(du, std::abs(t.rows[k].u_egr_pct - ref.u[k][0]) +
                            std::abs(t.rows[k].u_vgt_pct - ref.u[k][1]));
    }
    EXPECT_LT(dx, 1e-9) << s::scheme_name(scheme);
    EXPECT_LT(du, 1e-7) << s::scheme_name(scheme);
    // the error of the last offset (0.05 bar, 0.01) decays: 20 s later it is a small part of it
    // (the tuned weights, docs/tuning.md, buy a calm EGR valve and VGT with a slow p_im: 21 % of
    // the step is left after 20 s on this node's model), and it keeps falling
    const Eigen::Vector2d e = mean_error(t, sc.size() - 25, sc.size());
    const Eigen::Vector2d e_before = mean_error(t, sc.size() - 275, sc.size() - 250);
    EXPECT_LT(e[0] / 0.05 + e[1] / 0.01, 0.3) << s::scheme_name(scheme) << " e " << e.transpose();
    EXPECT_LT(e[0] / 0.05 + e[1] / 0.01, e_before[0] / 0.05 + e_before[1] / 0.01)
        << s::scheme_name(scheme) << " e " << e.transpose() << " u " << t.rows.back().u_egr_pct
        << " " << t.rows.back().u_vgt_pct;
  }
}
