#include "mpqp/qp_factor.hpp"

#include <cmath>

namespace empc::mpqp::detail {

namespace {

// Rotation (c, s) with c a + s b = hypot(a, b) and -s a + c b = 0.
struct Givens {
  double c = 1.0, s = 0.0, h = 0.0;
  Givens(double a, double b) {
    h = std::sqrt(a * a + b * b);  // entries are far from overflow; hypot is slow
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
  if (d_.size() != n) {
    d_.resize(n);
    v_.resize(n);
    w_.resize(n);
  }
  q_ = 0;
}

double ActiveFactor::project(const Eigen::Ref<const Eigen::VectorXd>& a) {
  const int n = dim(), k = n - q_;
  d_.noalias() = J_.transpose() * a;
  const double length = d_.norm();
  if (k <= 0) return length;
  // One Householder reflection P on J's last k columns maps d[q..n-1] onto its first entry
  // (J2 <- J2 P keeps J2 an H-orthonormal basis of the same space, and d2 <- P d2). Cheaper and
  // better vectorized than a sweep of Givens rotations.
  auto d2 = d_.tail(k);
  const double tail = k > 1 ? d2.tail(k - 1).squaredNorm() : 0.0;
  if (tail > 0.0) {
    const double alpha = d2[0];
    const double norm = std::sqrt(alpha * alpha + tail);
    const double beta = alpha >= 0.0 ? -norm : norm;  // P d2 = beta e1, no cancellation in v
    auto v = v_.head(k);
    v = d2;
    v[0] -= beta;
    const double scale = 2.0 / v.squaredNorm();
    auto w = w_.head(n);
    w.noalias() = J_.rightCols(k) * v;
    J_.rightCols(k).noalias() -= (scale * w) * v.transpose();
    d2.setZero();
    d2[0] = beta;
  }
  if (d_[q_] < 0.0) {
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
  auto rq = r.head(q_);
  rq = d_.head(q_);
  R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(rq);
}

void ActiveFactor::equality_solution(const Eigen::VectorXd& rhs, Eigen::VectorXd& lambda,
                                     Eigen::VectorXd& x_shift) const {
  const auto Rq = R_.topLeftCorner(q_, q_);
  auto lq = lambda.head(q_);
  lq = rhs.head(q_);
  // w = R^-T rhs; then x_shift = J1 R lambda = J1 w and lambda = R^-1 w.
  Rq.transpose().triangularView<Eigen::Lower>().solveInPlace(lq);
  x_shift.noalias() = J_.leftCols(q_) * lq;
  Rq.triangularView<Eigen::Upper>().solveInPlace(lq);
}

}  // namespace empc::mpqp::detail
