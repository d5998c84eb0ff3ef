#include "mpqp/critical_region.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "mpqp/lp.hpp"

namespace empc::mpqp {

ScaledProblem scale_to_unit_box(const Problem& P) {
  ScaledProblem S;
  S.center = 0.5 * (P.theta_lb + P.theta_ub);
  S.halfwidth = 0.5 * (P.theta_ub - P.theta_lb);
  for (Eigen::Index q = 0; q < S.halfwidth.size(); ++q)
    if (!(S.halfwidth(q) > 0))
      throw InputError((P.name.empty() ? std::string("problem") : P.name) +
                       ": key 'theta_ub': expected theta_lb < theta_ub for the offline solver, but "
                       "entry " +
                       std::to_string(q) + " has an empty width");
  const Eigen::MatrixXd D = S.halfwidth.asDiagonal();
  S.P = P;
  S.P.f = P.f + P.F * S.center;
  S.P.F = P.F * D;
  S.P.b = P.b + P.B * S.center;
  S.P.B = P.B * D;
  S.P.theta_lb = -Eigen::VectorXd::Ones(P.p());
  S.P.theta_ub = Eigen::VectorXd::Ones(P.p());
  return S;
}

RegionBuilder::RegionBuilder(const Problem& scaled)
    : P_(scaled), n_(scaled.n()), m_(scaled.m()), p_(scaled.p()), llt_(scaled.H) {
  G_.resize(n_, p_ + 1);
  G_ << scaled.F, scaled.f;
}

bool RegionBuilder::build(const std::vector<int>& S, RegionRows& out) const {
  const int k = static_cast<int>(S.size());
  if (k > n_) return false;
  // Affine maps of s are kept as n x (p+1) matrices [linear part, constant].
  // Equality-constrained QP on the active rows (unit-norm), solved through a QR factorization of
  // A_S' instead of the Gram matrix A_S H^-1 A_S': with a slack weight 1e4..1e5 times the move
  // weights, the Gram matrix squares a condition number of ~1e7 into one beyond 1e11 on sets that
  // satisfy LICQ with margin (two soft limits whose rows differ in one small coefficient), which
  // a Gram-based test rejected and whose multipliers it computed with ~1e-5 relative error.
  Eigen::MatrixXd Z(n_, p_ + 1), Lam(k, p_ + 1);
  if (k == 0) {
    Z = -llt_.solve(G_);
  } else {
    Eigen::MatrixXd AS(k, n_), C(k, p_ + 1);
    for (int a = 0; a < k; ++a) {
      const double w = P_.A.row(S[a]).norm();
      if (!(w > 0)) return false;
      AS.row(a) = P_.A.row(S[a]) / w;
      C.row(a) << P_.B.row(S[a]) / w, P_.b(S[a]) / w;
    }
    // LICQ: the unit-norm active rows must be linearly independent, decided on their own
    // geometry (column-pivoted QR of A_S'), independently of the scaling of H.
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(AS.transpose());
    qr.setThreshold(1e-10);
    if (qr.rank() < k) return false;
    const Eigen::MatrixXd Q = qr.householderQ();
    const Eigen::MatrixXd R1 = qr.matrixR().topLeftCorner(k, k).triangularView<Eigen::Upper>();
    const auto perm = qr.colsPermutation();
    // A_S' P = Q1 R1: A_S z = C  <=>  R1' Q1' z = P' C.
    const Eigen::MatrixXd PtC = perm.transpose() * C;
    const Eigen::MatrixXd Q1 = Q.leftCols(k);
    const Eigen::MatrixXd Zp = Q1 * R1.transpose().triangularView<Eigen::Lower>().solve(PtC);
    Z = Zp;
    if (k < n_) {  // minimise over the null space N of A_S: z = Zp + N w
      const Eigen::MatrixXd N = Q.rightCols(n_ - k);
      const Eigen::LLT<Eigen::MatrixXd> red(N.transpose() * P_.H * N);
      Z -= N * red.solve(N.transpose() * (P_.H * Zp + G_));
    }
    // Multipliers: A_S' lambda = -(H z + g)  <=>  R1 P' lambda = -Q1' (H z + g).
    const Eigen::MatrixXd rhs = -Q1.transpose() * (P_.H * Z + G_);
    Lam = perm * R1.triangularView<Eigen::Upper>().solve(rhs);
    // A multiplier that is identically zero (or negative) leaves no interior where the row is
    // strictly active: the region is that of the set without the row (weakly active everywhere).
    const double scale = 1.0 + Lam.cwiseAbs().maxCoeff();
    for (int a = 0; a < k; ++a)
      if (Lam.row(a).head(p_).norm() <= 1e-11 * scale && Lam(a, p_) <= 1e-11 * scale) return false;
  }
  if (!Z.allFinite() || !Lam.allFinite()) return false;
  out.K = Z.leftCols(p_);
  out.k = Z.col(p_);
  const int rows = m_ + 2 * p_;
  out.A.resize(rows, p_);
  out.b.resize(rows);
  out.tags.assign(static_cast<std::size_t>(rows), 0);
  std::vector<char> in(static_cast<std::size_t>(m_), 0);
  for (int a = 0; a < k; ++a) in[S[a]] = 1;
  int r = 0;
  for (int a = 0; a < k; ++a) {  // lambda_a(s) >= 0  <=>  -L_a s <= l_a
    out.A.row(r) = -Lam.row(a).head(p_);
    out.b(r) = Lam(a, p_);
    out.tags[r++] = m_ + S[a];
  }
  for (int i = 0; i < m_; ++i) {
    if (in[i]) continue;
    // A_i z(s) = A_i K s + A_i k  <=  b_i + B_i s
    out.A.row(r) = P_.A.row(i) * out.K - P_.B.row(i);
    out.b(r) = P_.b(i) - P_.A.row(i).dot(out.k);
    out.tags[r++] = i;
  }
  for (int q = 0; q < p_; ++q) {
    out.A.row(r).setZero();
    out.A(r, q) = 1.0;
    out.b(r) = 1.0;
    out.tags[r++] = 2 * m_ + q;
    out.A.row(r).setZero();
    out.A(r, q) = -1.0;
    out.b(r) = 1.0;
    out.tags[r++] = 2 * m_ + p_ + q;
  }
  return normalize_rows(out.A, out.b, out.tags);
}

}  // namespace empc::mpqp
