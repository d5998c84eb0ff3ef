// The condensed FB and FF mpQPs against independent references: the infinite-horizon LQR of the
// augmented system (computed here by Riccati iteration), a forward simulation of the prediction
// recursion as DESIGN.md writes it, and the unblocked problem restricted to the blocking subspace.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "common/error.hpp"
#include "explicit/formulate/export_mpqp.hpp"
#include "explicit/formulate/move_blocking.hpp"
#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/formulate/theta_box.hpp"
#include "point_fixture.hpp"

using namespace empc::expl;
namespace mpqp = empc::mpqp;
using empc::test::test_point;

namespace {

// Riccati difference iteration to convergence (independent of the doubling in dare.cpp), in the
// Joseph form P <- (A - BK)'P(A - BK) + K'RK + Q, which stays symmetric positive semidefinite.
Eigen::MatrixXd lqr_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Eigen::MatrixXd P = Q, K;
  for (int k = 0; k < 100000; ++k) {
    K = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
    const Eigen::MatrixXd Acl = A - B * K;
    Eigen::MatrixXd Pn = Acl.transpose() * P * Acl + K.transpose() * R * K + Q;
    Pn = 0.5 * (Pn + Pn.transpose());
    const bool done = (Pn - P).cwiseAbs().maxCoeff() < 1e-14 * Pn.cwiseAbs().maxCoeff();
    P = Pn;
    if (done) break;
  }
  return (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
}

Eigen::VectorXd random_in(const Eigen::VectorXd& lb, const Eigen::VectorXd& ub, std::mt19937& g) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd t(lb.size());
  for (Eigen::Index i = 0; i < t.size(); ++i) t(i) = lb(i) + u(g) * (ub(i) - lb(i));
  return t;
}

// Which block a step's input belongs to (-1 after the last block), from the lengths alone.
int block_of(const std::vector<int>& lengths, int j) {
  int end = 0;
  for (size_t i = 0; i < lengths.size(); ++i) {
    end += lengths[i];
    if (j < end) return static_cast<int>(i);
  }
  return -1;
}

struct Simulated {
  double cost = 0;
  double input_violation = -1e300;  // max over every step of the input limit rows
  std::vector<double> state_rows;   // C x_j - d - s eps at the constrained steps, in order
};

// The FB prediction exactly as DESIGN.md writes it, stepped forward.
Simulated simulate_fb(const PointModel& m, const CondensedMpc& c, const Eigen::VectorXd& z,
                      const Eigen::VectorXd& theta) {
  const int N = m.design.N;
  const std::vector<int> L = c.block_lengths;
  const double eps = z(c.slack_index());
  Eigen::Vector2d dx = theta.segment<2>(0), e = theta.segment<2>(2);
  Eigen::Vector2d x = theta.segment<2>(4) + dx;  // x_0 = x_(-1) + dx_0
  Eigen::Vector2d u = theta.segment<2>(6);       // u_(-1)
  Simulated s;
  size_t next = 0;
  for (int j = 0; j <= N; ++j) {
    if (next < c.state_steps.size() && c.state_steps[next] == j) {
      const Eigen::VectorXd v = m.C * x - m.d - eps * Eigen::VectorXd::Ones(m.C.rows());
      for (Eigen::Index r = 0; r < v.size(); ++r) s.state_rows.push_back(v(r));
      ++next;
    }
    if (j == N) {
      Eigen::Vector4d xa;
      xa << dx, e;
      s.cost += xa.dot(c.P_terminal * xa);
      break;
    }
    // du_j: the block's move at the block's first step, zero elsewhere and after the last.
    Eigen::Vector2d du = Eigen::Vector2d::Zero();
    const int b = block_of(L, j);
    if (b >= 0 && j == block_starts(L)[static_cast<size_t>(b)]) du = z.segment<2>(2 * b);
    u += du;
    s.input_violation =
        std::max({s.input_violation, (u - m.u_max).maxCoeff(), (m.u_min - u).maxCoeff()});
    s.cost += e.dot(m.fb.Qe * e) + du.dot(m.fb.R * du);
    dx = m.A * dx + m.B * du;
    e = e + dx;
    x = x + dx;
  }
  s.cost += m.fb.mu * eps * eps;
  return s;
}

// The FF prediction as DESIGN.md writes it: xt_(j+1) = A xt_j + B ut_j, e_j = xt_j - rt.
Simulated simulate_ff(const PointModel& m, const CondensedMpc& c, const Eigen::VectorXd& z,
                      const Eigen::VectorXd& theta) {
  const int N = m.design.N;
  const double eps = z(c.slack_index());
  Eigen::Vector2d xt = theta.head<2>();
  const Eigen::Vector2d rt = theta.tail<2>();
  Simulated s;
  size_t next = 0;
  for (int j = 0; j <= N; ++j) {
    const Eigen::Vector2d e = xt - rt;
    if (next < c.state_steps.size() && c.state_steps[next] == j) {
      const Eigen::VectorXd v = m.C * (xt + m.x_ss) - m.d - eps * Eigen::VectorXd::Ones(m.C.rows());
      for (Eigen::Index r = 0; r < v.size(); ++r) s.state_rows.push_back(v(r));
      ++next;
    }
    if (j == N) {
      s.cost += e.dot(c.P_terminal * e);
      break;
    }
    const int b = block_of(c.block_lengths, j);
    const Eigen::Vector2d ut = z.segment<2>(2 * (b >= 0 ? b : c.blocks - 1));
    const Eigen::Vector2d u = m.u_ss + ut;
    s.input_violation =
        std::max({s.input_violation, (u - m.u_max).maxCoeff(), (m.u_min - u).maxCoeff()});
    s.cost += e.dot(m.ff.Q * e) + ut.dot(m.ff.R * ut);
    xt = m.A * xt + m.B * ut;
  }
  s.cost += m.ff.mu * eps * eps;
  return s;
}

void expect_matches_simulation(const PointModel& m, const CondensedMpc& c, bool fb, int seed) {
  std::mt19937 g(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  const mpqp::Problem& P = c.problem;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd theta = random_in(P.theta_lb, P.theta_ub, g);
    Eigen::VectorXd z(P.n());
    for (Eigen::Index i = 0; i < z.size(); ++i) z(i) = 5.0 * nd(g);
    z(c.slack_index()) = std::abs(0.1 * nd(g));
    const Simulated s = fb ? simulate_fb(m, c, z, theta) : simulate_ff(m, c, z, theta);
    EXPECT_NEAR(c.cost(z, theta), s.cost, 1e-9 * std::max(1.0, s.cost));
    const Eigen::VectorXd rows = P.A * z - P.b - P.B * theta;
    EXPECT_NEAR(rows.head(c.input_rows).maxCoeff(), s.input_violation, 1e-9);
    EXPECT_NEAR(rows(c.slack_row()), -z(c.slack_index()), 1e-15);
    ASSERT_EQ(static_cast<int>(s.state_rows.size()), c.state_rows);
    for (int r = 0; r < c.state_rows; ++r)
      EXPECT_NEAR(rows(c.slack_row() + 1 + r), s.state_rows[static_cast<size_t>(r)], 1e-9);
  }
}

}  // namespace

TEST(FbFormulation, UnconstrainedFirstMoveIsTheInfiniteHorizonLqrMove) {
  // The DARE terminal weight makes the finite-horizon optimum the infinite-horizon one, for any
  // N, as long as no constraint is active.
  PointModel m = test_point();
  Eigen::MatrixXd Aa = Eigen::MatrixXd::Zero(4, 4), Ba(4, 2), Qa = Eigen::MatrixXd::Zero(4, 4);
  Aa << m.A, Eigen::Matrix2d::Zero(), m.A, Eigen::Matrix2d::Identity();
  Ba << m.B, m.B;
  Qa.bottomRightCorner(2, 2) = m.fb.Qe;
  const Eigen::MatrixXd K = lqr_gain(Aa, Ba, Qa, m.fb.R);

  for (int N : {50, 3}) {
    const CondensedMpc c = build_fb_mpqp(m, MpcDesign::unblocked(N));
    const mpqp::Problem& P = c.problem;
    const Eigen::LLT<Eigen::MatrixXd> llt(P.H);
    std::mt19937 g(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::VectorXd theta = fb_steady_theta(m);
      theta.head<2>() << 0.002 * u(g), 0.0005 * u(g);
      theta.segment<2>(2) << 0.01 * u(g), 0.002 * u(g);
      const Eigen::VectorXd z = llt.solve(-(P.f + P.F * theta));
      // Near the steady state the unconstrained optimum is feasible, so it is the QP's optimum.
      EXPECT_LE((P.A * z - P.b - P.B * theta).maxCoeff(), 0.0);
      EXPECT_NEAR(z(c.slack_index()), 0.0, 1e-12);
      const Eigen::Vector2d lqr = -K * theta.head<4>();
      EXPECT_LT((c.first_move(z) - lqr).norm(), 1e-8 * std::max(1.0, lqr.norm()))
          << "N = " << N << ": " << c.first_move(z).transpose() << " vs " << lqr.transpose();
    }
  }
}

TEST(FbFormulation, CondensedCostAndConstraintsEqualTheSimulatedPrediction) {
  PointModel m = test_point();
  expect_matches_simulation(m, build_fb_mpqp(m), true, 11);
  m.design = MpcDesign::unblocked(12);
  expect_matches_simulation(m, build_fb_mpqp(m), true, 12);
  m.design.blocking.lengths = {3, 1, 5};  // shorter than N: the input is held after it
  m.design.constrained_steps = {12};
  expect_matches_simulation(m, build_fb_mpqp(m), true, 13);
}

TEST(FfFormulation, CondensedCostAndConstraintsEqualTheSimulatedPrediction) {
  PointModel m = test_point();
  expect_matches_simulation(m, build_ff_mpqp(m), false, 21);
  m.design = MpcDesign::unblocked(12);
  expect_matches_simulation(m, build_ff_mpqp(m), false, 22);
  m.design.blocking.lengths = {2, 2, 3};
  m.design.constrained_steps = {1, 7};
  expect_matches_simulation(m, build_ff_mpqp(m), false, 23);
}

TEST(MoveBlocking, BlocksOfLengthOneReproduceTheUnblockedProblem) {
  for (MpcKind kind : {MpcKind::Fb, MpcKind::Ff}) {
    PointModel m = test_point();
    MpcDesign ones = MpcDesign::unblocked(50);
    ones.blocking.lengths.assign(50, 1);
    const mpqp::Problem a = build_mpqp(kind, m, MpcDesign::unblocked(50)).problem,
                        b = build_mpqp(kind, m, ones).problem;
    EXPECT_EQ(a.H, b.H);
    EXPECT_EQ(a.F, b.F);
    EXPECT_EQ(a.A, b.A);
    EXPECT_EQ(a.b, b.b);
    EXPECT_EQ(a.B, b.B);
  }
}

TEST(MoveBlocking, BlockedProblemIsTheUnblockedOneOnTheBlockingSubspace) {
  // Blocking restricts the N free inputs to v = M w. The cost of the blocked problem must be
  // the unblocked cost composed with M, and its state rows the unblocked rows composed with M.
  for (MpcKind kind : {MpcKind::Fb, MpcKind::Ff}) {
    PointModel m = test_point();
    MpcDesign full = m.design;
    full.blocking.lengths.clear();
    const CondensedMpc cb = build_mpqp(kind, m, m.design), cf = build_mpqp(kind, m, full);
    const auto T = blocking_maps(kind == MpcKind::Fb ? MoveKind::Rate : MoveKind::Absolute,
                                 m.design.blocking.lengths, m.design.N, 2);
    const int nwb = 2 * cb.blocks, nwf = 2 * cf.blocks;
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nwf + 1, nwb + 1);
    for (int j = 0; j < m.design.N; ++j) M.middleRows(2 * j, 2).leftCols(nwb) = T[j];
    M(nwf, nwb) = 1.0;  // eps is eps
    const double tol = 1e-9 * cf.problem.H.cwiseAbs().maxCoeff();
    EXPECT_LT((cb.problem.H - M.transpose() * cf.problem.H * M).cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((cb.problem.F - M.transpose() * cf.problem.F).cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((cb.Y - cf.Y).cwiseAbs().maxCoeff(), tol);
    const Eigen::MatrixXd As_b = cb.problem.A.bottomRows(cb.state_rows),
                          As_f = cf.problem.A.bottomRows(cf.state_rows) * M;
    EXPECT_LT((As_b - As_f).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(cb.problem.B.bottomRows(cb.state_rows), cf.problem.B.bottomRows(cf.state_rows));
  }
}

TEST(MoveBlocking, ProblemSizesFollowTheBlocksAndConstrainedSteps) {
  PointModel m = test_point();
  for (int nc = 1; nc <= 5; ++nc) {
    m.design.blocking = doubling_blocking(nc, 50);
    const CondensedMpc fb = build_fb_mpqp(m), ff = build_ff_mpqp(m);
    const int rows = 4 * nc + 1 + 4 * static_cast<int>(m.design.constrained_steps.size());
    EXPECT_EQ(fb.problem.n(), 2 * nc + 1);
    EXPECT_EQ(fb.problem.m(), rows);
    EXPECT_EQ(fb.problem.p(), 8);
    EXPECT_EQ(ff.problem.n(), 2 * nc + 1);
    EXPECT_EQ(ff.problem.m(), rows);
    EXPECT_EQ(ff.problem.p(), 4);
  }
  EXPECT_THROW(doubling_blocking(6, 50), std::invalid_argument);
}

TEST(ThetaBox, ContainsTheSteadyStateAndFollowsThePhysicalRanges) {
  const PointModel m = test_point();
  const ThetaBox fb = fb_theta_box(m), ff = ff_theta_box(m);
  EXPECT_TRUE(fb.contains(fb_steady_theta(m)));
  EXPECT_TRUE(ff.contains(ff_steady_theta()));
  EXPECT_EQ(fb.ub.segment<2>(2), m.ranges.x_hi - m.ranges.r_lo);
  EXPECT_EQ(fb.lb.segment<2>(6), m.u_min);
  EXPECT_EQ(ff.lb.head<2>(), m.ranges.x_lo - m.x_ss);
  EXPECT_EQ(build_fb_mpqp(m).problem.theta_ub, fb.ub);
  // The model-derived bound on one sample's change dominates every vertex of the box.
  const Eigen::Vector2d bound = dx_max_from_model(m);
  for (int v = 0; v < 16; ++v) {
    Eigen::Vector2d x, u;
    x << (v & 1 ? m.ranges.x_hi : m.ranges.x_lo)(0), (v & 2 ? m.ranges.x_hi : m.ranges.x_lo)(1);
    u << (v & 4 ? m.u_max : m.u_min)(0), (v & 8 ? m.u_max : m.u_min)(1);
    const Eigen::Vector2d dx =
        (m.A - Eigen::Matrix2d::Identity()) * (x - m.x_ss) + m.B * (u - m.u_ss);
    EXPECT_TRUE((dx.cwiseAbs().array() <= bound.array() + 1e-15).all());
  }
}

TEST(BadInput, NamesThePointAndTheField) {
  auto message = [](PointModel m, MpcKind kind) {
    try {
      build_mpqp(kind, m, m.design);
    } catch (const empc::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PointModel m = test_point();
  m.fb.R(1, 1) = 0.0;  // the FB QP would not be strictly convex
  EXPECT_NE(message(m, MpcKind::Fb).find("point node (3, 7): key 'fb.R'"), std::string::npos);
  m = test_point();
  m.ff.R(0, 0) = -1.0;
  EXPECT_NE(message(m, MpcKind::Ff).find("key 'ff.R'"), std::string::npos);
  m = test_point();
  m.ranges.x_hi(0) = 1.5;  // below x_ss = 1.6: Theta misses the steady state
  EXPECT_NE(message(m, MpcKind::Fb).find("point node (3, 7): key 'ranges'"), std::string::npos);
  EXPECT_NE(message(m, MpcKind::Ff).find("steady state"), std::string::npos);
  m = test_point();
  m.design.blocking.lengths = {10, 20, 30};
  EXPECT_NE(message(m, MpcKind::Fb).find("design.blocking"), std::string::npos);
  m = test_point();
  m.design.constrained_steps = {5, 3};
  EXPECT_NE(message(m, MpcKind::Ff).find("design.constrained_steps"), std::string::npos);
  m = test_point();
  m.u_ss(1) = 10.0;  // below u_min
  EXPECT_NE(message(m, MpcKind::Fb).find("key 'u_ss'"), std::string::npos);
  m = test_point();
  m.fb.Qe.setZero();  // no error weighted: the integrators are undetectable, no stabilizing DARE
  EXPECT_NE(message(m, MpcKind::Fb).find("fb.Qe"), std::string::npos);
}

TEST(ExportMpqp, WritesBothProblemsAsCanonicalJsonThatReadsBackEqual) {
  const PointModel m = test_point();
  const auto dir = std::filesystem::temp_directory_path() / "empc_test_export_mpqp";
  std::filesystem::remove_all(dir);
  const auto paths = export_point_mpqps(m, dir);
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(paths[0].filename(), "node__3__7__fb.json");
  const mpqp::Problem fb = mpqp::load_problem(paths[0]), ff = mpqp::load_problem(paths[1]);
  const mpqp::Problem fb0 = build_fb_mpqp(m).problem, ff0 = build_ff_mpqp(m).problem;
  EXPECT_EQ(fb.name, fb0.name);
  EXPECT_LT((fb.H - fb0.H).cwiseAbs().maxCoeff(), 1e-12 * fb0.H.cwiseAbs().maxCoeff());
  EXPECT_LT((fb.B - fb0.B).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((ff.F - ff0.F).cwiseAbs().maxCoeff(), 1e-12 * ff0.F.cwiseAbs().maxCoeff());
  EXPECT_EQ(ff.theta_lb, ff0.theta_lb);
  // A bad point writes nothing.
  PointModel badm = m;
  badm.name = "bad";
  badm.fb.mu = 0;
  EXPECT_THROW(export_point_mpqps(badm, dir), empc::InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad_ff.json"));
  std::filesystem::remove_all(dir);
}
