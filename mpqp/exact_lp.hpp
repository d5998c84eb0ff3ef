#pragma once
// Exact linear programming (CGAL's solver over Gmpzf) for the decisions a floating-point LP
// cannot make: when the double optimum lies within tolerance of the threshold being tested.
// The data are the doubles as given; the arithmetic on them is exact.
#include <Eigen/Dense>
#include <vector>

namespace empc::mpqp {

enum class ExactLpAnswer { AtMost, Above, Infeasible, Unbounded };

// Compares max c'x s.t. A_r x <= b_r (r in `rows`, x free) with `rhs`, exactly: a floating-point
// answer proven exactly when there is one (exact_lp_certificate.hpp), else the exact solver.
ExactLpAnswer exact_max_compare(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                const std::vector<int>& rows, const Eigen::VectorXd& c, double rhs);

// The same answer from CGAL's solver alone (milliseconds; the tests compare the two).
ExactLpAnswer exact_max_compare_solver(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                       const std::vector<int>& rows, const Eigen::VectorXd& c,
                                       double rhs);

// Whether {A x <= b} (unit rows) holds a ball of radius above r (r < cap), exactly: the
// Chebyshev LP max rho s.t. A x + rho <= b, rho <= cap, compared with r.
bool exact_holds_ball_above(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double r,
                            double cap);

}  // namespace empc::mpqp
