// The runtime's outputs equal the online QP (explicit/online_mpc) on a recorded closed-loop
// trajectory at a grid node of the real grid, float64 blob, to 1e-9: the node's FB and FF
// controllers compiled for real (mpQP, reduction, tree), the closed loop run on the node's LPV
// model with a mismatched plant and set-point steps large enough to saturate the actuators, and
// every recorded step redone as the QPs the explicit controllers stand for.
#include <gtest/gtest.h>

#include <algorithm>

#include "empc/empc.h"
#include "explicit/formulate/online_mpc.hpp"
#include "real_grid_blob.hpp"

namespace {

using namespace empc;

struct Recorded {
  empc_inputs in;
  empc_state before;
  empc_outputs out;
};

// The closed loop at `node` in `mode`: plant x+ = x_ss + A_p (x - x_ss) + B_p (u - u_ss) with the
// model's A and a 15 % larger B (so the integral action works), set-point offsets switched in.
std::vector<Recorded> closed_loop(const std::vector<std::uint8_t>& blob, const grids::GridPoint& p,
                                  const expl::PointModel& m, int mode) {
  empc_ctrl c;
  EXPECT_EQ(empc_init(&c, blob.data(), blob.size()), EMPC_OK);
  empc_reset_to(&c, m.u_ss[0], m.u_ss[1]);
  const Eigen::Vector2d offsets[] = {{0.0, 0.0},   {0.4, 0.05},  {-0.3, 0.1},
                                     {0.8, -0.08}, {-0.5, -0.1}, {0.2, 0.15}};
  Eigen::Vector2d x = m.x_ss;
  std::vector<Recorded> rec;
  for (int k = 0; k < 600; ++k) {
    const Eigen::Vector2d r = p.r + offsets[k / 100];
    Recorded s;
    s.in = empc_inputs{x[0], x[1], p.n_e_rpm, p.fuel_mg, r[0], r[1], mode};
    empc_get_state(&c, &s.before);
    EXPECT_EQ(empc_step(&c, &s.in, &s.out), EMPC_OK);
    rec.push_back(s);
    const Eigen::Vector2d u(s.out.u_egr, s.out.u_vgt);
    x = m.x_ss + m.A * (x - m.x_ss) + 1.15 * m.B * (u - m.u_ss);
  }
  return rec;
}

TEST(RuntimeMatchesOnlineQp, ClosedLoopAtAGridNodeFloat64) {
  const sim::OnlineGrid& g = test::real_online_grid();
  const int node = test::middle_node_with_one_variant(g);
  ASSERT_GE(node, 0);
  const expl::PointModel& m = g.models[static_cast<std::size_t>(node)][0];
  expl::ControllerTable t = sim::test::unconstrained_table(g);
  expl::GridNodeTables& nt = t.nodes[static_cast<std::size_t>(node)];
  nt.fb[0] = test::compiled_controller(nt.fb[0], expl::MpcKind::Fb, m);
  nt.ff[0] = test::compiled_controller(nt.ff[0], expl::MpcKind::Ff, m);
  ASSERT_GT(nt.fb[0].laws.size(), 1u);  // the constraints do shape the law
  const auto blob = expl::write_blob(t, expl::BlobScalar::Float64);
  const grids::GridPoint& p = sim::test::real_grid().points[static_cast<std::size_t>(node)];

  expl::OnlineMpc fb(expl::MpcKind::Fb, m, m.design), ff(expl::MpcKind::Ff, m, m.design);
  const mpqp::Problem& P = fb.condensed().problem;
  const Eigen::LLT<Eigen::MatrixXd> llt(P.H);
  const mpqp::Problem& Pf = ff.condensed().problem;
  const Eigen::LLT<Eigen::MatrixXd> llt_ff(Pf.H);
  for (const int mode : {EMPC_MODE_FB, EMPC_MODE_MPC_FF}) {
    fb.reset_warm_start();
    ff.reset_warm_start();
    const std::vector<Recorded> rec = closed_loop(blob, p, m, mode);
    int compared = 0, constrained = 0, saturated = 0;  // constrained: FB or FF QP
    double worst = 0;
    for (std::size_t k = 0; k < rec.size(); ++k) {
      const Recorded& s = rec[k];
      const Eigen::Vector2d x(s.in.p_im, s.in.x_egr), r(s.in.r_p_im, s.in.r_x_egr);
      // theta as the paper forms it, from the runtime's previous step
      const Eigen::Vector2d x_prev =
          s.before.have_prev ? Eigen::Vector2d(s.before.x_prev[0], s.before.x_prev[1]) : x;
      const Eigen::Vector2d u_prev(s.before.u_prev[0], s.before.u_prev[1]);
      Eigen::Vector2d u_ff = Eigen::Vector2d::Zero();
      if (mode == EMPC_MODE_MPC_FF) {
        const Eigen::Vector2d x_ff =
            k == 0 ? x : Eigen::Vector2d(s.before.x_ff[0], s.before.x_ff[1]);
        if (k > 0) {  // the FF model state is the node's LPV model driven by the last u_ff
          const Recorded& q = rec[k - 1];
          const Eigen::Vector2d xf0 = k == 1 ? Eigen::Vector2d(q.in.p_im, q.in.x_egr)
                                             : Eigen::Vector2d(q.before.x_ff[0], q.before.x_ff[1]);
          const Eigen::Vector2d pred =
              m.x_ss + m.A * (xf0 - m.x_ss) +
              m.B * (Eigen::Vector2d(q.out.u_ff[0], q.out.u_ff[1]) - m.u_ss);
          EXPECT_LE((pred - x_ff).cwiseAbs().maxCoeff(), 1e-12) << "step " << k;
        }
        expl::OnlineStep st;
        u_ff = ff.ff_input(x_ff, r, &st);
        ASSERT_TRUE(st.ok()) << "step " << k;
        if (!(s.out.flags & EMPC_F_THETA_FF_CLAMPED)) {
          const double e =
              std::max(std::abs(u_ff[0] - s.out.u_ff[0]), std::abs(u_ff[1] - s.out.u_ff[1]));
          worst = std::max(worst, e);
          EXPECT_LE(e, 1e-9) << "FF, step " << k;
          const Eigen::VectorXd th_ff = expl::ff_theta(m, x_ff, r);
          const Eigen::Vector2d free_ff = -llt_ff.solve(Pf.f + Pf.F * th_ff).head<2>();
          if ((st.move - free_ff).cwiseAbs().maxCoeff() > 1e-6) ++constrained;
        }
      }
      const Eigen::Vector2d ff_prev =
          k == 0 ? u_ff : Eigen::Vector2d(s.before.u_ff_prev[0], s.before.u_ff_prev[1]);
      const Eigen::Vector2d ubar = u_prev + u_ff - ff_prev;
      expl::OnlineStep st;
      const Eigen::VectorXd th = expl::fb_theta(x, x_prev, r, ubar);
      fb.fb_input(x, x_prev, r, ubar, &st);
      ASSERT_TRUE(st.ok()) << "step " << k;
      if (s.out.flags & (EMPC_F_THETA_FB_CLAMPED | EMPC_F_THETA_FF_CLAMPED)) continue;
      ++compared;
      const Eigen::Vector2d unconstrained = -llt.solve(P.f + P.F * th).head<2>();
      if ((st.move - unconstrained).cwiseAbs().maxCoeff() > 1e-6) ++constrained;
      const Eigen::Vector2d u = (ubar + st.move).cwiseMax(m.u_min).cwiseMin(m.u_max);
      if ((u - (ubar + st.move)).cwiseAbs().maxCoeff() > 0) ++saturated;
      const double e =
          std::max({std::abs(st.move[0] - s.out.du0[0]), std::abs(st.move[1] - s.out.du0[1]),
                    std::abs(u[0] - s.out.u_egr), std::abs(u[1] - s.out.u_vgt)});
      worst = std::max(worst, e);
      EXPECT_LE(e, 1e-9) << "FB, mode " << mode << ", step " << k;
    }
    // The comparison covers a good part of the run (the larger set-point steps take theta_ff
    // outside the compiled box, where the runtime clamps and the QP does not), and the
    // constraints were active in a good part of it: in FB mode in the FB QP, with the FF MPC in
    // either QP (the FF MPC takes the set-point steps, so the FB QP is then seldom constrained).
    EXPECT_GE(compared, 250) << "mode " << mode;
    EXPECT_GE(constrained, 50) << "mode " << mode;
    RecordProperty(mode == EMPC_MODE_FB ? "fb_max_error" : "mpc_ff_max_error",
                   std::to_string(worst));
    std::printf(
        "mode %d: %d steps compared, %d with active constraints, %d saturated, max |error| %.3g\n",
        mode, compared, constrained, saturated, worst);
  }
}

}  // namespace
