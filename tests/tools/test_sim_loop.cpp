// The closed loop on the engine model: integral action of the online FB MPC, explicit (the C
// runtime on a blob) against online (the QPs) on the same step semantics.
#include <gtest/gtest.h>

#include <cmath>

#include "explicit/blob_writer.hpp"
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
  // At a grid node the set-point steps by +0.1 bar p_im and then also -0.02 x_egr; with the
  // integral action of the rate-based FB MPC the error must vanish, though the LPV model is
  // only an approximation of the engine.
  const empc::grids::GridPoint& p = s::test::real_grid().at(5, 3);  // 1437.5 rpm, 82 mg
  ASSERT_TRUE(p.feasible);
  ASSERT_GT(p.r[1], 0.05) << "the test needs EGR at this point to step x_egr down";
  const s::Scenario sc = s::node_scenario(p.n_e_rpm, p.fuel_mg, 24, {{0.1, 0.0}, {0.1, -0.02}});
  auto ctrl = s::make_online_controller(online_grid(), s::Impl::Online);
  const s::Trace t = run(*ctrl, s::Scheme::Fb, sc);
  ASSERT_EQ(t.rows.size(), sc.size());
  const std::size_t part = sc.size() / 3;
  // right after the first step the error is the step itself (the test can fail) ...
  EXPECT_GT(std::abs(t.rows[part + 1].p_im_Pa - t.rows[part + 1].r_p_im_Pa) * 1e-5, 0.08);
  // ... and at the end of each part it is gone
  for (std::size_t end : {2 * part, sc.size()}) {
    const Eigen::Vector2d e = mean_error(t, end - 50, end);
    EXPECT_LT(e[0], 2e-3) << "p_im error in the last second before sample " << end;
    EXPECT_LT(e[1], 1e-3) << "x_egr error in the last second before sample " << end;
  }
  const s::RunMetrics m = s::run_metrics(t, s::EngineLimits{}, sc.dt_s);
  EXPECT_EQ(m.qp_failed, 0);
}

TEST(SimLoop, ExplicitRuntimeAndOnlineAgreeOnTheSameLaws) {
  // A float64 blob of the unconstrained critical regions: where no constraint is active it is
  // the explicit MPC, and the online QP gives the same move. On a node and inside a cell, each
  // scheme: the runtime's trajectory and the online one agree to 1e-6.
  const s::OnlineGrid& g = online_grid();
  const std::vector<std::uint8_t> blob =
      empc::expl::write_blob(s::test::unconstrained_table(g), empc::expl::BlobScalar::Float64);
  const empc::grids::GridPoint& p = s::test::real_grid().at(5, 3);
  const empc::grids::GridPoint& q = s::test::real_grid().at(6, 4);
  ASSERT_TRUE(p.feasible && q.feasible);
  const std::vector<Eigen::Vector2d> offsets = {{0.03, 0.0}, {0.03, -0.01}};
  for (const s::Scenario& sc : {s::node_scenario(p.n_e_rpm, p.fuel_mg, 9, offsets),
                                s::node_scenario(0.6 * p.n_e_rpm + 0.4 * q.n_e_rpm,
                                                 0.3 * p.fuel_mg + 0.7 * q.fuel_mg, 9, offsets)}) {
    for (s::Scheme scheme : {s::Scheme::Fb, s::Scheme::LutFf, s::Scheme::MpcFf}) {
      auto ex = s::make_explicit_controller(blob, "test blob");
      auto on = s::make_online_controller(g, s::Impl::Online);
      const s::Trace a = run(*ex, scheme, sc), b = run(*on, scheme, sc);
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
    EXPECT_EQ(node.fb.size(), grid.points[n].tuning.size());
    // the steady state lies in every box (the runtime would clamp otherwise)
    for (std::size_t sl = 0; sl < node.fb.size(); ++sl) {
      Eigen::VectorXd th(8);
      th << 0, 0, 0, 0, node.x_ss, node.u_ss;
      EXPECT_TRUE((th.array() >= node.fb[sl].theta_lb.array()).all() &&
                  (th.array() <= node.fb[sl].theta_ub.array()).all());
    }
    if (node.fb.size() == 2) {
      // slot 1 is the upper x_egr region
      const auto& t = grid.points[n].tuning;
      EXPECT_DOUBLE_EQ(node.x_egr_split, std::max(t[0].x_egr_lo, t[1].x_egr_lo));
    }
  }
}
