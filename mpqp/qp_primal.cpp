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
  for (int it = 0; it < max_iter; ++it) {
    res.iterations = it + 1;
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
    if (p.norm() <= 1e-13 * (1.0 + z.norm())) {
      int leave = -1;
      double most = -1e-12 * (1.0 + g.norm());
      for (int j = 0; j < k; ++j)
        if (lam(j) < most) {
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
    for (int i = 0; i < m; ++i) {
      if (inW[i] || scale_(i) == 0.0) continue;
      const double ap = A_.row(i).dot(p);
      if (ap <= piv) continue;
      const double t = std::max(0.0, b(i) - A_.row(i).dot(z)) / ap;
      if (t < alpha) {
        alpha = t;
        block = i;
      }
    }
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
