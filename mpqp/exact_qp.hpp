#pragma once
// An independent, exact reference for the dense QP solver:
//   min_z 1/2 z'Hz + g'z   s.t.   A z <= b
// solved by CGAL's QP solver in exact arithmetic (CGAL::Gmpzf; the double input is converted
// exactly), then rounded to double. Slow (milliseconds for a handful of variables); meant for
// tests and verification, not for the loop. CGAL's headers stay inside exact_qp.cpp.
#include <Eigen/Dense>

#include "mpqp/qp_dense.hpp"

namespace empc::mpqp {

struct ExactQpResult {
  QpStatus status = QpStatus::NumericalError;  // Optimal or Infeasible
  Eigen::VectorXd z;       // optimal point rounded to double (empty unless Optimal)
  Eigen::VectorXd lambda;  // multipliers rounded to double: Hz + g + A'lambda = 0, lambda >= 0
  double objective = 0.0;  // the exact optimal value, rounded once
};

// H must be symmetric positive semidefinite (only its lower triangle is read); a bounded problem
// is expected (H positive definite guarantees it) with its solution inside |z_j| < 2^39; otherwise
// std::runtime_error. Feasibility is decided within |z_j| <= 2^40.
ExactQpResult solve_qp_exact(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                             const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

// The parametric QP at theta, g = f + F theta and b + B theta formed exactly (not in double): on
// an ill-conditioned active set (two near-parallel rows amplify the right-hand side's rounding by
// 1e5 and more) the double sums alone move the solution by more than verify's 1e-8.
ExactQpResult solve_qp_exact_at(const Eigen::MatrixXd& H, const Eigen::VectorXd& f,
                                const Eigen::MatrixXd& F, const Eigen::MatrixXd& A,
                                const Eigen::VectorXd& b, const Eigen::MatrixXd& B,
                                const Eigen::VectorXd& theta);

}  // namespace empc::mpqp
