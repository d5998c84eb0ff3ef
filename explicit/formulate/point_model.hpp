#pragma once
// Everything the two MPC formulations need at one grid point: the LPV model there, its steady
// state, the limits, the tuning and the horizon design. Model units (docs/conventions.md):
// x = [p_im bar, x_egr fraction], u = [u_egr %, u_vgt %]. The grid builder fills one per node
// and per tuning-region variant; explicit/ condenses it into the FB and FF mpQPs.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace empc::expl {

// Move blocking. The horizon's input steps are split into consecutive blocks of the given
// lengths (each >= 1, sum <= N). Within a block the input u is constant; after the last block
// it is held at the last block's value up to step N-1. So the decision has one move per block:
//  - FB (rate-based): du_j is free at the first step of each block and 0 everywhere else
//    (in particular du = 0 after the last block);
//  - FF (absolute): ut_j equals the block's value on every step of the block, and the last
//    block's value on every step after it.
// Empty lengths means no blocking: N blocks of length 1 (N free moves, as the paper).
struct MoveBlocking {
  std::vector<int> lengths;
};

struct MpcDesign {
  int N = 50;             // prediction horizon, steps of 20 ms
  MoveBlocking blocking;  // see above
  // Prediction steps j (1..N) at which the state limits C x_j <= d + eps are imposed, strictly
  // increasing. Empty means every step 1..N.
  std::vector<int> constrained_steps;

  // The paper's design: N free moves, state limits at every step.
  static MpcDesign unblocked(int N = 50) {
    MpcDesign d;
    d.N = N;
    return d;
  }
};

struct FbWeights {
  Eigen::Matrix2d Qe = Eigen::Matrix2d::Identity();  // tracking error, >= 0
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();   // input rate du, > 0
  double mu = 1e4;                                   // slack, eps^2, > 0
};

struct FfWeights {
  Eigen::Matrix2d Q = Eigen::Matrix2d::Identity();  // e = xt - rt, >= 0
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();  // ut = u - u_ss, > 0
  double mu = 1e4;                                  // slack, eps^2, > 0
};

// Physical ranges the parameter boxes Theta are derived from (docs/theta_box.md).
struct PhysicalRanges {
  Eigen::Vector2d x_lo, x_hi;  // every state the engine reaches, anywhere on the grid
  Eigen::Vector2d r_lo, r_hi;  // every set-point the controllers are asked to track
  Eigen::Vector2d dx_max;      // largest |x_k - x_(k-1)| over one 20 ms sample (> 0)
  double ubar_margin = 0.0;    // widening of [u_min, u_max] for ubar = u + du_ff, percent
};

struct PointModel {
  std::string name;      // names the point in every error, e.g. "node (3, 7)"
  Eigen::Matrix2d A, B;  // x_(k+1) - x_ss = A (x_k - x_ss) + B (u_k - u_ss)
  Eigen::Vector2d x_ss, u_ss;
  Eigen::Vector2d u_min, u_max;  // hard actuator limits
  // State limits C x <= d (engine limits remapped onto x), one slack shared by all rows. Rows
  // should be scaled so that a violation of 1 means the same in every row; `slack_scale` (one
  // entry per row, > 0, empty = all 1) gives row i the bound d_i + slack_scale_i * eps.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(0, 2);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(0);
  Eigen::VectorXd slack_scale;
  FbWeights fb;
  FfWeights ff;
  PhysicalRanges ranges;
  MpcDesign design;  // horizon, blocking and constrained steps of the explicit build
};

// Box state limits x_lo <= x <= x_hi as rows of C x <= d.
void set_state_box(PointModel& model, const Eigen::Vector2d& x_lo, const Eigen::Vector2d& x_hi);

// Checks the model (shapes, finiteness, limits containing the steady state, weights definite,
// blocking and constrained steps consistent with N). Throws InputError
// "point <name>: key '<field>': expected ..." on the first fault.
void validate(const PointModel& model);

// The block lengths the design implies: its blocking, or N ones when it has none.
std::vector<int> block_lengths(const MpcDesign& design);
// The constrained steps the design implies: its list, or 1..N when it is empty.
std::vector<int> constrained_steps(const MpcDesign& design);

}  // namespace empc::expl
