#include "mpqp/exact_lp_certificate.hpp"

#include <CGAL/Gmpzf.h>

#include <cfloat>
#include <cmath>
#include <limits>

#include "mpqp/lp.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {
namespace {

using ET = CGAL::Gmpzf;  // exact for +, -, * on doubles

// The sign of a'x - beta, exact: a floating-point filter (Higham's bound on a dot product's
// rounding, doubled, plus the underflow floor) and Gmpzf when the filter cannot tell.
int sign_of_affine(const double* a, std::ptrdiff_t stride, const double* x, int d, double beta) {
  double s = -beta, mag = std::abs(beta);
  for (int j = 0; j < d; ++j) {
    const double t = a[j * stride] * x[j];
    s += t;
    mag += std::abs(t);
  }
  const double u = std::numeric_limits<double>::epsilon() / 2;
  const double n = d + 2;
  const double err = 2 * (n * u / (1 - n * u)) * mag + n * DBL_MIN;
  if (s > err) return 1;
  if (s < -err) return -1;
  ET e = ET(-beta);
  for (int j = 0; j < d; ++j) e = e + ET(a[j * stride]) * ET(x[j]);
  return CGAL::sign(e);
}

struct Rows {
  Eigen::MatrixXd A;  // the rows as given
  Eigen::VectorXd b;
  Eigen::MatrixXd An;  // scaled to unit norm, for the floating-point solves
  Eigen::VectorXd bn;
  Eigen::VectorXd scale;  // An = A / scale
};

bool feasible_exactly(const Rows& r, const Eigen::VectorXd& x) {
  const int d = static_cast<int>(x.size());
  for (Eigen::Index i = 0; i < r.A.rows(); ++i)
    if (sign_of_affine(&r.A(i, 0), r.A.outerStride(), x.data(), d, r.b(i)) > 0) return false;
  return true;
}

// The box rows' bounds: lo_j <= x_j <= hi_j (infinite when the rows hold none).
void box_bounds(const Rows& r, Eigen::VectorXd& lo, Eigen::VectorXd& hi) {
  const Eigen::Index d = r.A.cols();
  lo = Eigen::VectorXd::Constant(d, -std::numeric_limits<double>::infinity());
  hi = -lo;
  for (Eigen::Index i = 0; i < r.A.rows(); ++i) {
    int nonzero = 0, at = -1;
    for (Eigen::Index j = 0; j < d; ++j)
      if (r.A(i, j) != 0.0) ++nonzero, at = static_cast<int>(j);
    if (nonzero != 1) continue;
    if (r.A(i, at) == 1.0) hi(at) = std::min(hi(at), r.b(i));
    if (r.A(i, at) == -1.0) lo(at) = std::max(lo(at), -r.b(i));
  }
}

// Whether y >= 0 on the rows W proves max c'x <= rhs: y'b + sum_j max(res_j lo_j, res_j hi_j)
// with res = c - A_W'y, all exact.
bool dual_bound_at_most(const Rows& r, const std::vector<int>& W, const Eigen::VectorXd& y,
                        const Eigen::VectorXd& c, double rhs) {
  Eigen::VectorXd lo, hi;
  box_bounds(r, lo, hi);
  const Eigen::Index d = r.A.cols();
  ET bound = ET(0.0);
  std::vector<ET> res(static_cast<std::size_t>(d), ET(0.0));
  for (Eigen::Index j = 0; j < d; ++j) res[static_cast<std::size_t>(j)] = ET(c(j));
  for (std::size_t k = 0; k < W.size(); ++k) {
    const ET yk(y(static_cast<Eigen::Index>(k)));
    bound = bound + yk * ET(r.b(W[k]));
    for (Eigen::Index j = 0; j < d; ++j)
      res[static_cast<std::size_t>(j)] = res[static_cast<std::size_t>(j)] - yk * ET(r.A(W[k], j));
  }
  for (Eigen::Index j = 0; j < d; ++j) {
    const ET& rj = res[static_cast<std::size_t>(j)];
    const int s = CGAL::sign(rj);
    if (s == 0) continue;
    const double limit = s > 0 ? hi(j) : lo(j);
    if (!std::isfinite(limit)) return false;
    bound = bound + rj * ET(limit);
  }
  return bound <= ET(rhs);
}

// Multipliers of the final working set, in the given rows' units, clipped at zero.
Eigen::VectorXd multipliers(const Rows& r, const std::vector<int>& W, const Eigen::VectorXd& c) {
  const Eigen::Index d = r.A.cols(), k = static_cast<Eigen::Index>(W.size());
  Eigen::MatrixXd AWt(d, k);
  for (Eigen::Index i = 0; i < k; ++i) AWt.col(i) = r.An.row(W[static_cast<std::size_t>(i)]);
  Eigen::VectorXd y = AWt.colPivHouseholderQr().solve(c);
  for (Eigen::Index i = 0; i < k; ++i)
    y(i) = std::max(0.0, y(i)) / r.scale(W[static_cast<std::size_t>(i)]);
  return y;
}

}  // namespace

std::optional<ExactLpAnswer> certified_max_compare(const Eigen::MatrixXd& A,
                                                   const Eigen::VectorXd& b,
                                                   const std::vector<int>& rows,
                                                   const Eigen::VectorXd& c, double rhs) {
  const int d = static_cast<int>(A.cols()), m = static_cast<int>(rows.size());
  Rows r{Eigen::MatrixXd(m, d), Eigen::VectorXd(m), {}, {}, Eigen::VectorXd(m)};
  for (int i = 0; i < m; ++i) {
    r.A.row(i) = A.row(rows[static_cast<std::size_t>(i)]);
    r.b(i) = b(rows[static_cast<std::size_t>(i)]);
    r.scale(i) = r.A.row(i).norm();
    if (!(r.scale(i) > tol::kZeroLpRow)) return std::nullopt;
  }
  r.An = r.scale.cwiseInverse().asDiagonal() * r.A;
  r.bn = r.b.cwiseQuotient(r.scale);
  // A strictly interior start: the Chebyshev centre, checked exactly.
  const Ball ball = chebyshev_ball(r.An, r.bn, Eigen::VectorXd::Zero(d));
  if (!ball.held || !(ball.radius > tol::kCertifiedMinRadius)) return std::nullopt;
  if (!feasible_exactly(r, ball.center)) return std::nullopt;
  const LpResult lp = solve_lp(-c, r.An, r.bn, ball.center);
  if (lp.status != LpStatus::Optimal) return std::nullopt;
  // Above: the optimum (or a point pulled slightly towards the centre) beyond rhs.
  for (double pull : tol::kCertifiedPulls) {
    const Eigen::VectorXd x = lp.x + pull * (ball.center - lp.x);
    if (!feasible_exactly(r, x)) continue;
    if (sign_of_affine(c.data(), 1, x.data(), d, rhs) > 0) return ExactLpAnswer::Above;
    break;
  }
  if (lp.active.empty()) return std::nullopt;
  if (dual_bound_at_most(r, lp.active, multipliers(r, lp.active, c), c, rhs))
    return ExactLpAnswer::AtMost;
  return std::nullopt;
}

}  // namespace empc::mpqp
