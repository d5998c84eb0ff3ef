#pragma once
// Generated test problems of the air-path family: the 8-parameter rate-based 2x2 tracking MPC
// shaped like the FB MPC (DESIGN.md), condensed into the canonical mpQP, and a seeded generator of
// random members (issue 19: problems the solver has never seen). Self-contained on purpose: this
// is not the project's MPC formulation (explicit/formulate/mpc_mpqp.hpp), only problems of the same
// kind, with what explicit/ does not pose (hard state limits) so that the solver meets it anyway.
//
// theta = [dx_k (2), e_k (2), x_(k-1) (2), u_(k-1) (2)], z = [du at each block start (2 each),
// eps]. dx_(j+1) = A dx_j + B du_j, e_(j+1) = e_j + dx_(j+1), x_(j+1) = x_j + dx_(j+1), x_0 =
// x_(k-1) + dx_k; u_j = u_(k-1) + the moves so far. Cost sum_(j<N) e_(j+1)'Qe e_(j+1) + du_j'R
// du_j, the DARE weight of ([A 0; A I], [B; B], diag(0, Qe), R) on (dx_N, e_N) in place of the last
// stage's, + mu eps^2. Rows, in order of the steps j = 0..N-1: at a block start the input limits
// (u_max then u_min, per input), then at step j+1 when it is constrained the state limits
// C x_(j+1) <= d (+ slack_scale eps when soft); last eps >= 0.
#include <cstdint>
#include <string>
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::mpqp {

struct AirpathMpc {
  Eigen::Matrix2d A, B;          // plant: bar and fraction, per percent for B
  Eigen::Vector2d qe, r;         // diagonal weights of the error and of the moves
  double mu = 1e4;               // slack weight
  int N = 50;                    // horizon
  std::vector<int> starts;       // block starts: ascending, starts[0] = 0, all < N
  Eigen::Vector2d u_min, u_max;  // hard input limits [%]
  Eigen::MatrixXd C;             // state limits C x <= d, rows of 2
  Eigen::VectorXd d;
  Eigen::VectorXd slack_scale;         // per row of C: the soft bound is d + slack_scale eps
  std::vector<int> state_steps;        // constrained prediction steps, ascending in 1..N
  std::vector<char> hard;              // per state step: 1 = its limits are hard (no slack)
  Eigen::VectorXd theta_lb, theta_ub;  // 8 each
  std::string name;
};

// InputError naming the field on an inconsistent description.
Problem condense_airpath(const AirpathMpc& mpc);

// Ranges of the random members. Everything else is drawn as the generator's comment says.
struct RandomAirpathOptions {
  int min_blocks = 2, max_blocks = 3;
  int min_horizon = 8, max_horizon = 25;
  int max_state_steps = 3;
  double hard_probability = 0.3;  // of each constrained step's limits being hard
};

// A random member, a pure function of (seed, options): a stable plant (spectral radius
// 0.5..0.97), each weight log-uniform over 3 decades (qe 1..1e3, r 1e-4..1e-1, mu 1e3..1e6),
// blocks of varied lengths, state limits at random steps, hard or soft, with a box on x, a
// smoke-like row x_egr <= a - b p_im and a near-parallel sibling of it (relative difference
// 1e-6..1e-2), and a row nearly parallel to the upper limit of x_egr.
AirpathMpc random_airpath(std::uint64_t seed, const RandomAirpathOptions& options = {});

}  // namespace empc::mpqp
