#pragma once
// Factorization of a QP's working set in the H^-1 metric, as the Goldfarb-Idnani dual method keeps
// it. With H = L L' and N = [a_w1 ... a_wq] the working set's normals (columns),
//   L^-1 N = Q [R; 0],   J = L^-T Q,
// so that H^-1 = J J', the first q columns J1 of J satisfy H^-1 N = J1 R, and the last n - q
// columns J2 span the directions that leave every working-set row unchanged (N' J2 = 0).
// A row enters or leaves by Givens rotations on J's columns and R's rows: O(n^2) per change and no
// refactorization, and J stays orthogonal in the H metric to rounding, which is what makes the
// method numerically stable. Internal to the dense QP solver.
#include <Eigen/Dense>

namespace empc::mpqp::detail {

class ActiveFactor {
 public:
  // Starts from an empty working set with J = J0 = L^-T.
  void reset(const Eigen::MatrixXd& J0);

  int size() const { return q_; }
  int dim() const { return static_cast<int>(J_.rows()); }

  // d = J' a for a candidate normal a, then reflects J's columns q..n-1 so that d[q+1..n-1] = 0.
  // Afterwards d[q] >= 0 is the length of a's component outside the working set (0 when q == n)
  // and the primal direction that keeps the working set is d[q] * J.col(q). Returns ||d||, the
  // H^-1-length of a.
  // (a Ref: a column of A' is passed in place, not copied into a temporary vector)
  double project(const Eigen::Ref<const Eigen::VectorXd>& a);
  const Eigen::VectorXd& d() const { return d_; }
  double outside() const { return q_ < dim() ? d_[q_] : 0.0; }
  auto column(int j) const { return J_.col(j); }

  // Appends the normal projected last (R's new column is d[0..q]).
  void append();
  // Removes the working-set row at position k (0 <= k < q), retriangularizing R.
  void remove(int k);

  // Vectors below have at least n entries (so that they never reallocate); the first q are used.
  // r[0..q-1] = R^-1 d[0..q-1]: how the working set's multipliers move per unit of the
  // candidate's.
  void dual_direction(Eigen::VectorXd& r) const;
  // lambda[0..q-1] = (R'R)^-1 rhs[0..q-1] and x_shift = J1 R lambda = H^-1 N lambda (n entries),
  // for the equality-constrained minimizer of the working set: with rhs = N' x0 - b_W,
  // x = x0 - x_shift.
  void equality_solution(const Eigen::VectorXd& rhs, Eigen::VectorXd& lambda,
                         Eigen::VectorXd& x_shift) const;

 private:
  Eigen::MatrixXd J_;      // n x n
  Eigen::MatrixXd R_;      // n x n, upper triangular in its first q columns
  Eigen::VectorXd d_;      // n
  Eigen::VectorXd v_, w_;  // Householder workspace
  int q_ = 0;
};

}  // namespace empc::mpqp::detail
