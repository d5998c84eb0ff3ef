#pragma once
// The leaves of a point-location tree whose cells meet a polytope {theta : A theta <= b}, each
// with its cell (the half-spaces on its path), found by descending the tree with one LP per side
// test. Everything is in the tree's box-normalized coordinates s = (theta - c) ./ h, s in
// [-1, 1]^p, rows of unit norm: the polytopes met here are critical regions a few 1e-8 wide, and
// the LP's absolute tolerances (mpqp/dense_lp.hpp) assume that scale.
// Used to measure what a tree does inside a region it does not locate (left_out.hpp) and to
// locate slivers exactly (tree_slivers.hpp).
#include <Eigen/Dense>
#include <vector>

#include "explicit/controller_table.hpp"
#include "mpqp/partition.hpp"

namespace empc::expl {

struct HalfSpace {  // a's <= b, |a| = 1
  Eigen::VectorXd a;
  double b = 0;
};

// The box-normalization of a controller's box Theta.
struct UnitBox {
  Eigen::VectorXd c, h;  // centre and half-widths
  explicit UnitBox(const ExplicitController& controller);
  UnitBox(const Eigen::VectorXd& theta_lb, const Eigen::VectorXd& theta_ub);
  // a_theta' theta <= b_theta in s; false for a row that says nothing about theta (|a| ~ 0).
  bool to_unit(const Eigen::VectorXd& a_theta, double b_theta, HalfSpace& out) const;
  // The polytope's rows in s (rows that say nothing dropped).
  std::vector<HalfSpace> rows(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) const;
  Eigen::VectorXd theta(const Eigen::VectorXd& s) const { return c + h.cwiseProduct(s); }
};

// Chebyshev radius of `region` in the unit-box coordinates of [theta_lb, theta_ub] (the units of
// TreeOptions::side_tol and CompileOptions::min_radius).
double unit_box_radius(const mpqp::Region& region, const Eigen::VectorXd& theta_lb,
                       const Eigen::VectorXd& theta_ub);

struct MetLeaf {
  int node = -1;                // the leaf's index in controller.nodes
  std::vector<HalfSpace> path;  // its cell, in s (the box not included)
};

// Leaves whose cells meet the polytope `rows` (in s). An LP that cannot answer counts as meeting.
std::vector<MetLeaf> leaves_meeting(const ExplicitController& controller,
                                    const std::vector<HalfSpace>& rows);

// The largest error of the leaf's law against the law (K, k) (first nu rows used) over
// polytope ∩ the leaf's cell: an LP per output and sign, each maximizer measured as verify
// measures an error, |u_leaf - u|_inf / max(1, |u|_inf). Returns the largest (0 when every LP
// fails) and where it is reached (`worst`, left alone when no LP succeeds). At a lattice leaf,
// the largest over its laws: an upper bound, the lattice's value being one of theirs.
double law_error_in_cell(const ExplicitController& controller, const MetLeaf& leaf,
                         const std::vector<HalfSpace>& rows, const Eigen::MatrixXd& K,
                         const Eigen::VectorXd& k, Eigen::VectorXd* worst = nullptr);

}  // namespace empc::expl
