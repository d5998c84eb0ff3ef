#pragma once
// The compiled controllers of the whole grid, in memory: what the compiler produces and the blob
// writer serializes (runtime/include/empc/blob_format.h is its binary form). Model units
// throughout (docs/conventions.md): p_im in bar, x_egr as a fraction, u in percent.
#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace empc::expl {

// Binary search tree over hyperplanes of theta. An internal node sends theta to `left` when
// a' theta <= b and to `right` otherwise; a leaf (left == right == -1) names the law that holds,
// or, for a lattice leaf, the lattice that evaluates the few laws of its cell.
struct TreeNode {
  Eigen::VectorXd a;
  double b = 0;
  int left = -1, right = -1;
  int law = -1;      // law leaves only: index into ExplicitController::laws
  int lattice = -1;  // lattice leaves only (law == -1): index into ExplicitController::lattices
};

// Most laws one lattice leaf holds: a term is a bit mask over them.
inline constexpr int kMaxLatticeLaws = 16;

// A leaf whose cell holds a few laws, evaluated without locating the region: the first-move law
// is continuous and the cell is convex, so each output is a max of mins of its laws' rows
// (Tarela and Martinez's lattice form of a continuous piecewise-affine function):
//   u_j(theta) = max over masks m in terms[j] of min over bits i of m of laws[laws[i]] row j.
struct LatticeLeaf {
  std::vector<int> laws;                          // indices into ExplicitController::laws
  std::vector<std::vector<std::uint16_t>> terms;  // terms[j]: masks over `laws`, one per min term
};

// First-move law: u0(theta) = K theta + k (du_0 for the FB MPC, ut_0 for the FF MPC).
struct ExplicitLaw {
  Eigen::MatrixXd K;  // nu x p
  Eigen::VectorXd k;  // nu
};

struct ExplicitController {
  Eigen::VectorXd theta_lb, theta_ub;  // the compiled box Theta; the runtime clamps onto it
  std::vector<TreeNode> nodes;         // nodes[0] is the root
  std::vector<ExplicitLaw> laws;       // deduplicated
  std::vector<LatticeLeaf> lattices;   // lattice leaves' tables (empty unless the tree uses them)
  int p() const { return static_cast<int>(theta_lb.size()); }
};

// A grid node's controllers and the tables the runtime needs there.
// FB parameter theta_fb = [dx (2), e (2), x_prev (2), ubar_prev (2)], e = x - r.
// FF parameter theta_ff = [xt (2), rt (2)], xt = x_ff - x_ss, rt = r - x_ss.
struct GridNodeTables {
  bool feasible = true;        // false: above the full-load curve, values carried from a neighbour
  Eigen::Vector2d x_ss, u_ss;  // steady state (x_ss is also the set-point r at the node)
  Eigen::Matrix2d A, B;        // LPV model at the node (deviation form, 20 ms)
  Eigen::Vector2d Bf;          // fuel input column of the LPV model
  // One or two tuning-region variants: variant 1 applies when measured x_egr >= x_egr_split.
  std::vector<ExplicitController> fb, ff;
  double x_egr_split = 2.0;  // > 1 means "only variant 0"
};

struct ControllerTable {
  std::vector<double> speed_rpm, fuel_mg;  // grid axes, strictly increasing
  std::vector<GridNodeTables> nodes;       // row-major: nodes[i * fuel_mg.size() + j]
  Eigen::Vector2d u_min, u_max;            // actuator limits, percent
  double dt_s = 0.02;
};

}  // namespace empc::expl
