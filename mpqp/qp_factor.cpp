#include "mpqp/qp_factor.hpp"

#include <cmath>

namespace empc::mpqp::detail {

namespace {

// Rotation (c, s) with c a + s b = hypot(a, b) and -s a + c b = 0.
struct Givens {
  double c = 1.0, s = 0.0, h = 0.0;
  Givens(double a, double b) {
    h = std::hypot(a, b);
    if (h > 0.0) {
      c = a / h;
      s = b / h;
    }
  }
};

// Columns (u, v) <- (c u + s v, -s u + c v).
template <class U, class V>
void rotate(U&& u, V&& v, double c, double s) {
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double ui = u[i], vi = v[i];
    u[i] = c * ui + s * vi;
    v[i] = -s * ui + c * vi;
  }
}

}  // namespace

void ActiveFactor::reset(const Eigen::MatrixXd& J0) {
  const Eigen::Index n = J0.rows();
  J_ = J0;
  if (R_.rows() != n) R_.resize(n, n);
  if (d_.size() != n) d_.resize(n);
  q_ = 0;
}

double ActiveFactor::project(const Eigen::VectorXd& a) {
  const int n = dim();
  d_.noalias() = J_.transpose() * a;
  const double length = d_.norm();
  // Zero d[n-1], ..., d[q+1] from the bottom up; J's columns follow so that d = J' a still holds.
  for (int j = n - 1; j > q_; --j) {
    if (d_[j] == 0.0) continue;
    const Givens G(d_[j - 1], d_[j]);
    d_[j - 1] = G.h;
    d_[j] = 0.0;
    rotate(J_.col(j - 1), J_.col(j), G.c, G.s);
  }
  if (q_ < n && d_[q_] < 0.0) {
    d_[q_] = -d_[q_];
    J_.col(q_) = -J_.col(q_);
  }
  return length;
}

void ActiveFactor::append() {
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
  ++q_;
}

void ActiveFactor::remove(int k) {
  // Shift R's columns k+1..q-1 left: R becomes upper Hessenberg from column k on; rotations on
  // rows (j, j+1) restore the triangle and the same rotations on J's columns keep R = J1' N.
  for (int j = k; j < q_ - 1; ++j) R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
  for (int j = k; j < q_ - 1; ++j) {
    const double a = R_(j, j), b = R_(j + 1, j);
    if (b == 0.0) continue;
    const Givens G(a, b);
    R_(j, j) = G.h;
    R_(j + 1, j) = 0.0;
    for (int c = j + 1; c < q_ - 1; ++c) {
      const double rj = R_(j, c), rj1 = R_(j + 1, c);
      R_(j, c) = G.c * rj + G.s * rj1;
      R_(j + 1, c) = -G.s * rj + G.c * rj1;
    }
    rotate(J_.col(j), J_.col(j + 1), G.c, G.s);
  }
  --q_;
}

void ActiveFactor::dual_direction(Eigen::VectorXd& r) const {
  r = d_.head(q_);
  R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r);
}

void ActiveFactor::equality_solution(const Eigen::VectorXd& rhs, Eigen::VectorXd& lambda,
                                     Eigen::VectorXd& x_shift) const {
  const auto Rq = R_.topLeftCorner(q_, q_);
  lambda = rhs.head(q_);
  // w = R^-T rhs; then x_shift = J1 R lambda = J1 w and lambda = R^-1 w.
  Rq.transpose().triangularView<Eigen::Lower>().solveInPlace(lambda);
  x_shift.noalias() = J_.leftCols(q_) * lambda;
  Rq.triangularView<Eigen::Upper>().solveInPlace(lambda);
}

}  // namespace empc::mpqp::detail
