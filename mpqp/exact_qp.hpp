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

}  // namespace empc::mpqp
