#include "mpqp/qp_primal.hpp"

#include <algorithm>
#include <cmath>

#include "mpqp/lp.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

PrimalQp::PrimalQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A) : H_(H), A_(A) {
  scale_.resize(A.rows());
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double nrm = A.row(i).norm();
    scale_(i) = nrm > 0 ? 1.0 / nrm : 0.0;
    A_.row(i) *= scale_(i);
  }
  llt_.compute(H_);
}

namespace {

// b of the unit-norm rows (scale: 1 / row norm); a zero row never binds and gets b = 1. False
// when a zero row is violated (0 <= b_i fails): the QP is infeasible.
bool scaled_rhs(const Eigen::VectorXd& b_in, const Eigen::VectorXd& scale, double feas_tol,
                Eigen::VectorXd& b) {
  b = b_in.cwiseProduct(scale);
  for (Eigen::Index i = 0; i < b.size(); ++i)
    if (scale(i) == 0.0) {
      if (b_in(i) < -feas_tol) return false;
      b(i) = 1.0;  // 0 <= b_i always holds: never binding
    }
  return true;
}

// Phase I: min t s.t. A z - t <= b, t >= -1, from z (the unconstrained minimizer), which becomes
// a feasible point. False when the least violation exceeds feas_tol: infeasible.
bool phase_one(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double feas_tol,
               Eigen::VectorXd& z) {
  const Eigen::Index m = A.rows(), n = A.cols();
  if (m == 0) return true;
  const Eigen::VectorXd viol = A * z - b;
  if (!(viol.maxCoeff() > 0)) return true;
  Eigen::MatrixXd A1(m + 1, n + 1);
  A1.topLeftCorner(m, n) = A;
  A1.col(n).head(m).setConstant(-1.0);
  A1.row(m).setZero();
  A1(m, n) = -1.0;
  Eigen::VectorXd b1(m + 1);
  b1.head(m) = b;
  b1(m) = 1.0;
  Eigen::VectorXd x0(n + 1);
  x0.head(n) = z;
  x0(n) = std::max(-1.0, viol.maxCoeff());
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n + 1);
  c(n) = 1.0;
  const LpResult lp = solve_lp(c, A1, b1, x0);
  if (lp.x(n) > feas_tol) return false;
  z = lp.x.head(n);
  return true;
}

// The minimizer zW of the QP with the rows of W as equalities, and their multipliers lam.
void working_set_solve(const Eigen::MatrixXd& A, const Eigen::LLT<Eigen::MatrixXd>& llt,
                       const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                       const std::vector<int>& W, Eigen::VectorXd& zW, Eigen::VectorXd& lam) {
  const int k = static_cast<int>(W.size());
  if (k == 0) {
    zW = -llt.solve(g);
    lam.resize(0);
    return;
  }
  Eigen::MatrixXd AW(k, A.cols());
  Eigen::VectorXd bW(k);
  for (int j = 0; j < k; ++j) {
    AW.row(j) = A.row(W[j]);
    bW(j) = b(W[j]);
  }
  const Eigen::MatrixXd HiAt = llt.solve(AW.transpose());
  const Eigen::MatrixXd M = AW * HiAt;
  const Eigen::VectorXd Hig = llt.solve(g);
  lam = -M.ldlt().solve(bW + AW * Hig);
  zW = -Hig - HiAt * lam;
}

// The position in W of the row that leaves, or -1 when no multiplier is negative (optimal). The
// most negative multiplier leaves; under Bland's rule (after m + n iterations: degenerate
// vertices, where more rows are tight than the working set holds, e.g. soft limits that are
// linearly dependent right-hand side included, can cycle the first rule) the negative one of the
// smallest row index leaves (the entering row is already the smallest index among equal step
// lengths).
int leaving_position(const Eigen::VectorXd& lam, const std::vector<int>& W, bool bland,
                     const Eigen::VectorXd& g) {
  int leave = -1;
  double most = -tol::kPrimalMultiplier * (1.0 + g.norm());
  for (int j = 0; j < static_cast<int>(W.size()); ++j)
    if (bland ? (lam(j) < -tol::kPrimalMultiplier * (1.0 + g.norm()) &&
                 (leave < 0 || W[j] < W[leave]))
              : lam(j) < most) {
      most = lam(j);
      leave = j;
    }
  return leave;
}

// The ratio test along p from z: the first row outside the working set (and not in `skip`) that
// the step reaches, or -1 when the full step alpha = 1 is taken. Under Bland's rule, step lengths
// within rounding of the shortest count as ties, so that the smallest row index among the tight
// rows enters, not the one rounding favours.
int blocking_row(const Eigen::MatrixXd& A, const Eigen::VectorXd& scale, const Eigen::VectorXd& b,
                 const std::vector<char>& inW, const std::vector<int>& skip,
                 const Eigen::VectorXd& z, const Eigen::VectorXd& p, bool bland, double& alpha) {
  alpha = 1.0;
  int block = -1;
  const double piv = tol::kPrimalPivot * p.norm();
  const double tie = bland ? tol::kPrimalBlandTie : 0.0;
  for (int i = 0; i < static_cast<int>(A.rows()); ++i) {
    if (inW[i] || scale(i) == 0.0) continue;
    if (std::find(skip.begin(), skip.end(), i) != skip.end()) continue;
    const double ap = A.row(i).dot(p);
    if (ap <= piv) continue;
    const double t = std::max(0.0, b(i) - A.row(i).dot(z)) / ap;
    if (t < alpha - tie || (block < 0 && t < alpha)) {
      alpha = t;
      block = i;
    } else if (t < alpha && block >= 0) {
      alpha = t;  // a tie: the earlier (smaller) index stays
    }
  }
  return block;
}

// Whether row i of A lies in the span of the rows of W (its least-squares residual).
bool in_span(const Eigen::MatrixXd& A, const std::vector<int>& W, int i) {
  Eigen::MatrixXd AWt(A.cols(), static_cast<int>(W.size()));
  for (std::size_t j = 0; j < W.size(); ++j) AWt.col(static_cast<int>(j)) = A.row(W[j]);
  const Eigen::VectorXd a = A.row(i).transpose();
  const Eigen::VectorXd coef = AWt.colPivHouseholderQr().solve(a);
  return (AWt * coef - a).norm() <= tol::kPrimalSpan;
}

}  // namespace

QpResult PrimalQp::solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b_in,
                         double feas_tol) const {
  const int n = static_cast<int>(H_.rows());
  const int m = static_cast<int>(A_.rows());
  QpResult res;
  res.lambda = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd b;
  Eigen::VectorXd z = -llt_.solve(g);
  if (!scaled_rhs(b_in, scale_, feas_tol, b) || !phase_one(A_, b, feas_tol, z)) {
    res.status = QpStatus::Infeasible;
    return res;
  }
  // Phase II.
  std::vector<int> W;
  std::vector<char> inW(static_cast<std::size_t>(m), 0);
  const int max_iter = 10 * (m + n) + 50;
  Eigen::VectorXd lam, zW;
  std::vector<int> skip;  // rows found dependent on the working set in this iteration
  for (int it = 0; it < max_iter; ++it) {
    res.iterations = it + 1;
    const bool bland = it > m + n;
    const int k = static_cast<int>(W.size());
    working_set_solve(A_, llt_, g, b, W, zW, lam);
    const Eigen::VectorXd p = zW - z;
    // With n rows in the working set the step is rounding noise (no null space is left).
    if (k >= n || p.norm() <= tol::kPrimalStep * (1.0 + z.norm())) {
      const int leave = leaving_position(lam, W, bland, g);
      if (leave < 0) {
        res.status = QpStatus::Optimal;
        res.z = zW;
        for (int j = 0; j < k; ++j) res.lambda(W[j]) = lam(j) * scale_(W[j]);
        res.active = W;
        std::sort(res.active.begin(), res.active.end());
        res.objective = 0.5 * zW.dot(H_ * zW) + g.dot(zW);
        return res;
      }
      inW[W[leave]] = 0;
      W.erase(W.begin() + leave);
      continue;
    }
    double alpha = 1.0;
    const int block = blocking_row(A_, scale_, b, inW, skip, z, p, bland, alpha);
    // A blocking row in the span of the working set (more rows tight than independent ones, at
    // a degenerate vertex) blocks only through rounding in p: adding it would make the working
    // set dependent and the multipliers meaningless (the method then cycled). Such a row is
    // skipped, and the ratio test repeated without it.
    if (block >= 0 && k > 0 && in_span(A_, W, block)) {
      skip.push_back(block);
      --it;
      if (static_cast<int>(skip.size()) > m) break;
      continue;
    }
    skip.clear();
    z += alpha * p;
    if (block >= 0) {
      W.push_back(block);
      inW[block] = 1;
    }
  }
  res.status = QpStatus::IterationLimit;
  res.z = z;
  return res;
}

}  // namespace empc::mpqp
