#pragma once
// A cheap screen in front of the tight-subset search's test (solver.cpp). The search asks, for up
// to tol::kMaxSubsetCandidates sets c of unit rows, whether the rows are independent and
//   r = A_c' lam,  lam >= 0   (least squares, residual and signs within `tol`),
// which it decides with a fresh column-pivoted QR of A_c' per candidate. Most candidates fail
// clearly (r is far from their span, or a multiplier is clearly negative), and consecutive ones
// share their first rows (the search enumerates the subsets of one size in lexicographic order).
// The screen keeps a modified Gram-Schmidt basis (with one reorthogonalisation) of the current
// candidate's columns, re-orthogonalises only the columns after the prefix it shares with the
// previous candidate, and answers:
//   Reject: the QR test would reject (r is at least kScreenMargin * tol from the span of well
//           separated columns, or a multiplier is below -kScreenMargin * tol with a small error
//           bound),
//   Pass:   the QR test would pass (well separated columns, residual and multipliers within
//           tol / kScreenMargin),
//   Unsure: near-dependent columns or values near the thresholds: the caller runs the QR test.
// Cost: O(n k) per candidate that shares all but its last column with the previous one, against
// O(n k^2) and a few allocations for the QR. The decisions were compared with the QR's on every
// candidate of the benchmark problems (docs/mpqp_speed.md).
#include <Eigen/Dense>
#include <vector>

namespace empc::mpqp {

class SubsetScreen {
 public:
  enum class Verdict { Reject, Pass, Unsure };
  // U: n x m, column i the unit row i (all columns a candidate may use must be non-zero);
  // r: the vector to represent; tol: the search's residual and sign tolerance. U must outlive
  // the screen.
  SubsetScreen(const Eigen::MatrixXd& U, const Eigen::VectorXd& r, double tol);
  // `cols`: the candidate's column indices (distinct), in an order whose prefix is shared with
  // earlier calls (e.g. the base rows, then the picked rows ascending).
  Verdict test(const std::vector<int>& cols);

 private:
  // Appends column `id` to the basis; records it as a near-dependent column (bad_) when its
  // distance to the span of the earlier ones is below tol::kScreenGap.
  void push(int id);

  const Eigen::MatrixXd& U_;
  const double tol_;
  std::vector<int> ids_;     // the columns in the basis, in order
  int depth_ = 0;            // how many of them are valid
  int bad_ = -1;             // position of the first near-dependent column, -1: none
  Eigen::MatrixXd Q_, R_;    // A_c' = Q R (first depth_ columns), Q orthonormal
  Eigen::MatrixXd res_;      // res_.col(j): r minus its projection onto the first j columns
  Eigen::VectorXd y_, gap_;  // y_(j) = q_j' r; gap_(j) = R_(j, j)
};

}  // namespace empc::mpqp
