#pragma once
// Complexity reduction of a partition for the run time. Only the first move matters (the first nu
// rows of z: du_0 for the FB MPC, ut_0 for the FF MPC), so the laws are cut to those rows and
// deduplicated; the regions keep their geometry and point at the shared law. The point-location
// tree (tree.hpp) then needs to tell regions apart only where their first-move laws differ.
//
// Equality rule: two first-move laws L1 = (K1, k1), L2 = (K2, k2) are equal when, for every
// output row j, their largest difference over the box Theta,
//   max_theta |(K1_j - K2_j) theta + (k1_j - k2_j)| = |dK_j c + dk_j| + |dK_j| r
//   (c, r: the box's centre and half-widths),
// is at most min(rel_tol * S_j, abs_tol), where S_j is the largest |u_j| any of the partition's
// laws reaches over Theta (the output's own scale). The absolute cap matters where a law is
// steep: at a point where a valve has almost no authority (the EGR column of B ~ 1e-6, 500 rpm /
// 154 mg on some grids) the laws extrapolated over Theta reach |u| ~ 2e6, the relative rule alone
// allowed differences of 2e-3, and verify found moves 5e-6 off (1.4 % of the samples); the cap
// keeps every merged law within a tenth of verify's 1e-8 of the one it replaces. Laws are compared
// with the representatives found so far, in region order; a law equal to none becomes a new
// representative. Every region's law is thus within rel_tol * S of the law stored for it anywhere
// in Theta (no chaining of near-equal laws).
#include <Eigen/Dense>
#include <vector>

#include "explicit/controller_table.hpp"
#include "mpqp/partition.hpp"

namespace empc::expl {

struct ReduceOptions {
  double law_rel_tol = 1e-9;
  double law_abs_tol = 1e-9;  // in the outputs' units (% of actuator travel)
  // Merge same-law neighbours into convex unions (merge_regions.hpp) before locating.
  bool merge = false;
};

// One region to locate (an input region, or a convex union of same-law input regions when
// merging): its H-representation over theta and the index of its first-move law.
struct LocatedRegion {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  int law = -1;
};

struct ReducedPartition {
  Eigen::VectorXd theta_lb, theta_ub;
  std::vector<ExplicitLaw> laws;              // unique first-move laws
  std::vector<LocatedRegion> regions;         // what the tree locates
  std::vector<int> region_law;                // per input region: its law
  std::vector<int> located_of;                // per input region: the entry of `regions` holding it
  std::vector<std::vector<int>> law_regions;  // for each law, the input regions that use it
  Eigen::VectorXd output_scale;               // S_j of the equality rule (nu entries)
  int nu() const { return static_cast<int>(output_scale.size()); }
};

// Throws empc::InputError if nu exceeds a region's number of outputs, a region's sizes do not
// match the box, or the box is not bounded and non-empty.
ReducedPartition reduce_partition(const mpqp::Partition& partition, int nu,
                                  const ReduceOptions& options = {});

// Largest difference of the two laws' outputs over the box, per output row (see the rule above).
Eigen::VectorXd max_law_difference(const ExplicitLaw& a, const ExplicitLaw& b,
                                   const Eigen::VectorXd& theta_lb,
                                   const Eigen::VectorXd& theta_ub);

}  // namespace empc::expl
