#include "mpqp/qp_primal.hpp"

#include <algorithm>
#include <cmath>

#include "mpqp/lp.hpp"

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

QpResult PrimalQp::solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b_in,
                         double feas_tol) const {
  const int n = static_cast<int>(H_.rows());
  const int m = static_cast<int>(A_.rows());
  QpResult res;
  res.lambda = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd b = b_in.cwiseProduct(scale_);
  for (int i = 0; i < m; ++i)
    if (scale_(i) == 0.0) {
      if (b_in(i) < -feas_tol) {
        res.status = QpStatus::Infeasible;
        return res;
      }
      b(i) = 1.0;  // 0 <= b_i always holds: never binding
    }
  // Phase I: min t s.t. A z - t <= b, t >= -1, from z = unconstrained minimizer.
  Eigen::VectorXd z = -llt_.solve(g);
  if (m > 0) {
    const Eigen::VectorXd viol = A_ * z - b;
    if (viol.maxCoeff() > 0) {
      Eigen::MatrixXd A1(m + 1, n + 1);
      A1.topLeftCorner(m, n) = A_;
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
      if (lp.x(n) > feas_tol) {
        res.status = QpStatus::Infeasible;
        return res;
      }
      z = lp.x.head(n);
    }
  }
  // Phase II.
  std::vector<int> W;
  std::vector<char> inW(static_cast<std::size_t>(m), 0);
  const int max_iter = 10 * (m + n) + 50;
  Eigen::VectorXd lam;
  std::vector<int> skip;  // rows found dependent on the working set in this iteration
  auto depends_on = [&](const std::vector<int>& Wk, int i) {
    Eigen::MatrixXd AWt(n, static_cast<int>(Wk.size()));
    for (std::size_t j = 0; j < Wk.size(); ++j) AWt.col(static_cast<int>(j)) = A_.row(Wk[j]);
    const Eigen::VectorXd a = A_.row(i).transpose();
    const Eigen::VectorXd coef = AWt.colPivHouseholderQr().solve(a);
    return (AWt * coef - a).norm() <= 1e-10;
  };
  for (int it = 0; it < max_iter; ++it) {
    res.iterations = it + 1;
    const bool bland = it > m + n;
    const int k = static_cast<int>(W.size());
    Eigen::VectorXd zW;
    if (k == 0) {
      zW = -llt_.solve(g);
      lam.resize(0);
    } else {
      Eigen::MatrixXd AW(k, n);
      Eigen::VectorXd bW(k);
      for (int j = 0; j < k; ++j) {
        AW.row(j) = A_.row(W[j]);
        bW(j) = b(W[j]);
      }
      const Eigen::MatrixXd HiAt = llt_.solve(AW.transpose());
      const Eigen::MatrixXd M = AW * HiAt;
      const Eigen::VectorXd Hig = llt_.solve(g);
      lam = -M.ldlt().solve(bW + AW * Hig);
      zW = -Hig - HiAt * lam;
    }
    const Eigen::VectorXd p = zW - z;
    // With n rows in the working set the step is rounding noise (no null space is left).
    if (k >= n || p.norm() <= 1e-13 * (1.0 + z.norm())) {
      // The most negative multiplier leaves; after m + n iterations (degenerate vertices, where
      // more rows are tight than the working set holds, e.g. soft limits that are linearly
      // dependent right-hand side included, can cycle that rule) the negative one of the
      // smallest row index leaves (Bland's rule; the entering row is already the smallest index
      // among equal step lengths).
      int leave = -1;
      double most = -1e-12 * (1.0 + g.norm());
      for (int j = 0; j < k; ++j)
        if (bland ? (lam(j) < -1e-12 * (1.0 + g.norm()) && (leave < 0 || W[j] < W[leave]))
                  : lam(j) < most) {
          most = lam(j);
          leave = j;
        }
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
    int block = -1;
    const double piv = 1e-14 * p.norm();
    // Under Bland's rule, step lengths within rounding of the shortest count as ties, so that the
    // smallest row index among the tight rows enters, not the one rounding favours.
    const double tie = bland ? 1e-12 : 0.0;
    for (int i = 0; i < m; ++i) {
      if (inW[i] || scale_(i) == 0.0) continue;
      if (std::find(skip.begin(), skip.end(), i) != skip.end()) continue;
      const double ap = A_.row(i).dot(p);
      if (ap <= piv) continue;
      const double t = std::max(0.0, b(i) - A_.row(i).dot(z)) / ap;
      if (t < alpha - tie || (block < 0 && t < alpha)) {
        alpha = t;
        block = i;
      } else if (t < alpha && block >= 0) {
        alpha = t;  // a tie: the earlier (smaller) index stays
      }
    }
    // A blocking row in the span of the working set (more rows tight than independent ones, at
    // a degenerate vertex) blocks only through rounding in p: adding it would make the working
    // set dependent and the multipliers meaningless (the method then cycled). Such a row is
    // skipped, and the ratio test repeated without it.
    if (block >= 0 && k > 0 && depends_on(W, block)) {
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
