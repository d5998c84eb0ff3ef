#include "mpqp/exact_qp.hpp"

#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <stdexcept>
#include <vector>

namespace empc::mpqp {

namespace {
constexpr double kBox = 1099511627776.0;  // 2^40
}  // namespace

namespace {

// The QP with g and b given exactly (CGAL::Gmpzf), H and A as doubles (converted exactly).
ExactQpResult solve_exact(const Eigen::MatrixXd& H, const std::vector<CGAL::Gmpzf>& g,
                          const Eigen::MatrixXd& A, const std::vector<CGAL::Gmpzf>& b) {
  const int n = static_cast<int>(H.rows()), m = static_cast<int>(A.rows());
  // Every row "<=". The variables get the box |z_j| <= 2^40 instead of being free: CGAL's handling
  // of free variables is fragile (CGAL issue 8296 reports "unbounded" for a strictly convex QP),
  // and a box this wide changes no problem this project poses. A solution on the box is reported
  // as an error rather than returned.
  using NT = CGAL::Gmpzf;
  CGAL::Quadratic_program<NT> qp(CGAL::SMALLER, true, NT(-kBox), true, NT(kBox));
  // CGAL minimizes x'Dx + c'x and set_d takes the entries of 2D, i.e. of H itself. H's diagonal
  // is nonzero (positive definite), so every variable is known to CGAL.
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j)
      if (H(i, j) != 0.0) qp.set_d(i, j, NT(H(i, j)));
    if (g[static_cast<std::size_t>(i)] != 0) qp.set_c(i, g[static_cast<std::size_t>(i)]);
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j)
      if (A(i, j) != 0.0) qp.set_a(j, i, NT(A(i, j)));
    qp.set_b(i, b[static_cast<std::size_t>(i)]);
  }
  const auto sol = CGAL::solve_quadratic_program(qp, NT());
  ExactQpResult res;
  if (sol.is_infeasible()) {
    res.status = QpStatus::Infeasible;
    return res;
  }
  if (sol.is_unbounded()) throw std::runtime_error("solve_qp_exact: the QP is unbounded");
  if (!sol.is_optimal()) throw std::runtime_error("solve_qp_exact: CGAL returned no status");
  res.status = QpStatus::Optimal;
  res.z.resize(n);
  int j = 0;
  for (auto it = sol.variable_values_begin(); it != sol.variable_values_end(); ++it, ++j)
    res.z[j] = CGAL::to_double(*it);
  if (res.z.lpNorm<Eigen::Infinity>() >= 0.5 * kBox)
    throw std::runtime_error("solve_qp_exact: the solution lies beyond |z| = 2^39");
  // CGAL's certificate lambda satisfies c' + 2 x'D + lambda'A = 0 on free variables, which is
  // this project's sign convention already (lambda >= 0 on "<=" rows).
  res.lambda = Eigen::VectorXd::Zero(m);
  int i = 0;
  for (auto it = sol.optimality_certificate_begin(); it != sol.optimality_certificate_end();
       ++it, ++i)
    res.lambda[i] = CGAL::to_double(*it);
  res.objective = CGAL::to_double(sol.objective_value());
  return res;
}

// v + M theta, every product and sum exact.
std::vector<CGAL::Gmpzf> affine_exact(const Eigen::VectorXd& v, const Eigen::MatrixXd& M,
                                      const Eigen::VectorXd& theta) {
  std::vector<CGAL::Gmpzf> out(static_cast<std::size_t>(v.size()));
  for (int i = 0; i < v.size(); ++i) {
    CGAL::Gmpzf s(v[i]);
    for (int k = 0; k < theta.size(); ++k)
      if (M(i, k) != 0.0 && theta[k] != 0.0) s += CGAL::Gmpzf(M(i, k)) * CGAL::Gmpzf(theta[k]);
    out[static_cast<std::size_t>(i)] = s;
  }
  return out;
}

}  // namespace

ExactQpResult solve_qp_exact(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                             const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  const int n = static_cast<int>(H.rows()), m = static_cast<int>(A.rows());
  if (H.cols() != n || g.size() != n || (m > 0 && A.cols() != n) || b.size() != m)
    throw std::invalid_argument("solve_qp_exact: inconsistent sizes");
  return solve_exact(H, affine_exact(g, Eigen::MatrixXd::Zero(n, 0), Eigen::VectorXd()), A,
                     affine_exact(b, Eigen::MatrixXd::Zero(m, 0), Eigen::VectorXd()));
}

ExactQpResult solve_qp_exact_at(const Eigen::MatrixXd& H, const Eigen::VectorXd& f,
                                const Eigen::MatrixXd& F, const Eigen::MatrixXd& A,
                                const Eigen::VectorXd& b, const Eigen::MatrixXd& B,
                                const Eigen::VectorXd& theta) {
  const int n = static_cast<int>(H.rows()), m = static_cast<int>(A.rows());
  const int p = static_cast<int>(theta.size());
  if (H.cols() != n || f.size() != n || F.rows() != n || F.cols() != p ||
      (m > 0 && A.cols() != n) || b.size() != m || B.rows() != m || B.cols() != p)
    throw std::invalid_argument("solve_qp_exact_at: inconsistent sizes");
  return solve_exact(H, affine_exact(f, F, theta), A, affine_exact(b, B, theta));
}

}  // namespace empc::mpqp
