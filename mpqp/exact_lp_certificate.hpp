#pragma once
// A fast path in front of the exact LP (exact_lp.hpp): solve in floating point, then prove the
// answer with exact arithmetic on the doubles as given, so it is the exact LP's answer, only
// cheaper (microseconds instead of the milliseconds of CGAL's solver over Gmpzf).
//   Above:  a point x with A_r x <= b_r exactly and c'x > rhs exactly.
//   AtMost: such a point (the set is not empty) and multipliers y >= 0 on the rows with
//           y'b + max over the box rows of (c - A'y)'x <= rhs exactly (weak duality; the box
//           rows are those with one entry of +-1, as the tree's and the lattice's LPs carry).
// Nothing proven (an empty or flat set, a maximum at the threshold, a solve that failed): no
// answer, and the caller asks the exact LP. Infeasible and Unbounded are never answered here.
#include <Eigen/Dense>
#include <optional>
#include <vector>

#include "mpqp/exact_lp.hpp"

namespace empc::mpqp {

// The same question as exact_max_compare; an answer only when it is proven.
std::optional<ExactLpAnswer> certified_max_compare(const Eigen::MatrixXd& A,
                                                   const Eigen::VectorXd& b,
                                                   const std::vector<int>& rows,
                                                   const Eigen::VectorXd& c, double rhs);

}  // namespace empc::mpqp
