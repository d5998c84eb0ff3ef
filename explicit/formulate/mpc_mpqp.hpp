#pragma once
// The paper's two MPC formulations at one grid point, condensed into the canonical mpQP of
// mpqp/problem.hpp (DESIGN.md, "The two controllers at one grid point").
//
// FB MPC (rate-based, integral action): theta = [dx_0, e_0, x_(-1), u_(-1)] (8), decision
// z = [du at the first step of each move block (2 per block), eps] (2 Nc + 1). Prediction
// dx_(j+1) = A dx_j + B du_j, e_(j+1) = e_j + dx_(j+1), x_j = x_(j-1) + dx_j, u_j = u_(j-1) + du_j;
// cost sum_(j<N) e_j'Qe e_j + du_j'R du_j + [dx_N; e_N]'P [dx_N; e_N] + mu eps^2, P from the DARE
// of
// ([A 0; A I], [B; B], diag(0, Qe), R). Input limits hard at every step; state limits
// C x_j <= d + s eps at the design's constrained steps.
//
// FF MPC (deviation form): theta = [xt_0, rt] (4), decision z = [ut per block (2 per block),
// eps]. Prediction xt_(j+1) = A xt_j + B ut_j, e_j = xt_j - rt; cost sum_(j<N) e_j'Q e_j +
// ut_j'R ut_j + e_N'P e_N + mu eps^2, P from the DARE of (A, B, Q, R). Inputs hard,
// u_min - u_ss <= ut_j <= u_max - u_ss; state limits C (xt_j + x_ss) <= d + s eps.
//
// Rows of A: 4 per block (u <= u_max, -u <= -u_min; u is constant within a block and held after
// the last, so this is every step), then eps >= 0, then rows(C) per constrained step.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "explicit/formulate/point_model.hpp"
#include "mpqp/problem.hpp"

namespace empc::expl {

enum class MpcKind { Fb, Ff };
const char* to_string(MpcKind kind);

struct CondensedMpc {
  MpcKind kind = MpcKind::Fb;
  mpqp::Problem problem;  // name: "<point> FB" / "<point> FF"
  // The part of the cost that does not depend on z: the MPC cost is
  //   J(z, theta) = 1/2 z'Hz + (f + F theta)'z + 1/2 theta'Y theta   (f = 0 for both).
  Eigen::MatrixXd Y;
  Eigen::MatrixXd P_terminal;  // the DARE terminal weight used
  int blocks = 0;              // Nc
  std::vector<int> block_lengths;
  std::vector<int> state_steps;  // constrained prediction steps
  int input_rows = 0, state_rows = 0;

  int slack_index() const { return problem.n() - 1; }
  int slack_row() const { return input_rows; }
  // du_0 (FB) or ut_0 (FF) of a decision vector.
  Eigen::Vector2d first_move(const Eigen::VectorXd& z) const { return z.head<2>(); }
  // The full MPC cost of z at theta.
  double cost(const Eigen::VectorXd& z, const Eigen::VectorXd& theta) const;
};

// Validate the model (InputError naming the point on bad input: indefinite weights, a DARE
// without stabilizing solution, a Theta without the steady state, a QP not strictly convex)
// and condense. The design defaults to the model's own (the explicit build's).
CondensedMpc build_fb_mpqp(const PointModel& model, const MpcDesign& design);
CondensedMpc build_fb_mpqp(const PointModel& model);
CondensedMpc build_ff_mpqp(const PointModel& model, const MpcDesign& design);
CondensedMpc build_ff_mpqp(const PointModel& model);
CondensedMpc build_mpqp(MpcKind kind, const PointModel& model, const MpcDesign& design);

// Terminal weights: FB on [dx; e] (4 x 4), FF on e (2 x 2). InputError naming the point when
// the DARE has no stabilizing solution.
Eigen::MatrixXd fb_terminal_weight(const PointModel& model);
Eigen::MatrixXd ff_terminal_weight(const PointModel& model);

// Parameter vectors from signals (docs/conventions.md).
Eigen::VectorXd fb_theta(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev,
                         const Eigen::Vector2d& r, const Eigen::Vector2d& ubar_prev);
Eigen::VectorXd ff_theta(const PointModel& model, const Eigen::Vector2d& x_ff,
                         const Eigen::Vector2d& r);

}  // namespace empc::expl
