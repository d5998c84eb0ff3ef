#pragma once
// Baseline (b) of `empc bench runtime` done as a lean online controller would do it: the explicit
// build's own blocked QP at one grid node (condensed and factorized once, offline), every step
// forming theta, g = f + F theta and b + B theta in preallocated vectors, then
//  1. the warm start checked directly: the previous step's working set W taken as equalities,
//     its KKT system solved through the offline A H^-1 A' (a k x k Cholesky, k = |W| <= n), and
//     accepted when every multiplier is >= 0 and every row holds (the KKT conditions, so the
//     point is optimal). Most steps of a closed loop end here, in a few hundred flops;
//  2. otherwise the dense QP (Goldfarb-Idnani) through a kept workspace, warm-started from W.
// After the first step nothing is allocated (tests/runtime/test_dense_qp_no_alloc.cpp), so the
// timing is the QP's own work, not the heap's: the honest thing to hold the explicit runtime
// against. Same theta and same QP as expl::OnlineMpc, which the test checks step by step.
#include <Eigen/Dense>
#include <chrono>
#include <vector>

#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/formulate/point_from_grid.hpp"
#include "mpqp/qp_dense.hpp"

namespace empc::cli::benchrt {

class LeanBlockedMpc {
 public:
  LeanBlockedMpc(expl::MpcKind kind, const expl::PointModel& model);

  // FB: du_0 at theta = [x - x_prev; x - r; x_prev; ubar_prev] (expl::fb_theta).
  // FF: ut_0 at theta = [x_ff - x_ss; r - x_ss] (expl::ff_theta).
  // false (and the warm start dropped) when the QP did not solve; `move` is then left alone.
  bool fb_move(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev, const Eigen::Vector2d& r,
               const Eigen::Vector2d& ubar_prev, Eigen::Vector2d& move);
  bool ff_move(const Eigen::Vector2d& x_ff, const Eigen::Vector2d& r, Eigen::Vector2d& move);
  // The first move at theta as the runtime's step formed it (p entries: 8 FB, 4 FF).
  bool move_at(const double* theta, Eigen::Vector2d& move);
  void reset_warm_start() { warm_.clear(); }

  const expl::PointModel& model() const { return model_; }
  const mpqp::QpResult& last() const { return res_; }
  // Solves the warm-start check accepted, and solves it passed to the dense QP.
  long warm_accepted() const { return warm_accepted_; }
  long dense_solves() const { return dense_solves_; }
  // The last QP solve alone (DenseQp::solve, without forming theta, g and b), in ns.
  double last_solve_ns() const { return solve_ns_; }

 private:
  bool solve(Eigen::Vector2d& move);
  bool warm_start_is_optimal();
  void form_g_and_b();

  expl::MpcKind kind_;
  expl::PointModel model_;
  expl::CondensedMpc mpc_;
  mpqp::DenseQp qp_;
  mpqp::QpWorkspace ws_;
  mpqp::QpResult res_;
  Eigen::VectorXd theta_, g_, b_;
  std::vector<int> warm_;  // capacity n: copying the working set in never allocates
  double solve_ns_ = 0;
  long warm_accepted_ = 0, dense_solves_ = 0;
  // Offline, row-major: [F f], [B b], A, H, H^-1, A H^-1, A H^-1 A' and the row norms of A.
  std::vector<double> Ff_, Bb_, A_, H_, Hinv_, AHinv_, G_, row_norm_;
  // Per step (sized once): z, the multipliers of W, the k x k system's factor.
  std::vector<double> z_, lam_, S_;
};

}  // namespace empc::cli::benchrt
