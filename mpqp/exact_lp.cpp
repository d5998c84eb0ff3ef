#include "mpqp/exact_lp.hpp"

#include "mpqp/exact_lp_certificate.hpp"

// CGAL's QP headers are heavy: they are included here only.
#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

namespace empc::mpqp {

ExactLpAnswer exact_max_compare(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                const std::vector<int>& rows, const Eigen::VectorXd& c,
                                double rhs) {
  // Most questions are far from their threshold: a floating-point answer proven exactly.
  if (const auto proven = certified_max_compare(A, b, rows, c, rhs)) return *proven;
  return exact_max_compare_solver(A, b, rows, c, rhs);
}

ExactLpAnswer exact_max_compare_solver(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                       const std::vector<int>& rows, const Eigen::VectorXd& c,
                                       double rhs) {
  using ET = CGAL::Gmpzf;
  // Free variables, rows "<=".
  CGAL::Quadratic_program<double> lp(CGAL::SMALLER, false, 0.0, false, 0.0);
  const int d = static_cast<int>(A.cols());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const int i = rows[r];
    for (int j = 0; j < d; ++j)
      if (A(i, j) != 0.0) lp.set_a(j, static_cast<int>(r), A(i, j));
    lp.set_b(static_cast<int>(r), b(i));
  }
  // CGAL minimizes: min -c'x.
  for (int j = 0; j < d; ++j) lp.set_c(j, -c(j));
  const CGAL::Quadratic_program_solution<ET> sol = CGAL::solve_linear_program(lp, ET());
  if (sol.is_infeasible()) return ExactLpAnswer::Infeasible;
  if (sol.is_unbounded()) return ExactLpAnswer::Unbounded;
  // max c'x <= rhs  <=>  min(-c'x) >= -rhs
  const CGAL::Quotient<ET> value = sol.objective_value();
  const CGAL::Quotient<ET> threshold(ET(-rhs));
  return value >= threshold ? ExactLpAnswer::AtMost : ExactLpAnswer::Above;
}

bool exact_holds_ball_above(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double r,
                            double cap) {
  const Eigen::Index m = A.rows(), d = A.cols();
  Eigen::MatrixXd Ar(m + 1, d + 1);
  Eigen::VectorXd br(m + 1), c = Eigen::VectorXd::Zero(d + 1);
  Ar << A, Eigen::VectorXd::Ones(m), Eigen::RowVectorXd::Zero(d), 1.0;
  br << b, cap;
  c(d) = 1.0;
  std::vector<int> rows(static_cast<std::size_t>(m + 1));
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
  return exact_max_compare(Ar, br, rows, c, r) == ExactLpAnswer::Above;
}

}  // namespace empc::mpqp
