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
    : P_(scaled), n_(scaled.n()), m_(scaled.m()), p_(scaled.p()) {
  const Eigen::LLT<Eigen::MatrixXd> llt(scaled.H);
  Hinv_ = llt.solve(Eigen::MatrixXd::Identity(n_, n_));
  HiAt_ = Hinv_ * scaled.A.transpose();
  G_ = scaled.A * HiAt_;
  HiF_ = Hinv_ * scaled.F;
  AHiF_ = scaled.A * HiF_;
  Hif_ = Hinv_ * scaled.f;
  AHif_ = scaled.A * Hif_;
}

bool RegionBuilder::build(const std::vector<int>& S, RegionRows& out) const {
  const int k = static_cast<int>(S.size());
  if (k > n_) return false;
  Eigen::MatrixXd M(k, k), rhsL(k, p_);
  Eigen::VectorXd rhsl(k);
  for (int a = 0; a < k; ++a) {
    for (int c = 0; c < k; ++c) M(a, c) = G_(S[a], S[c]);
    rhsL.row(a) = P_.B.row(S[a]) + AHiF_.row(S[a]);
    rhsl(a) = P_.b(S[a]) + AHif_(S[a]);
  }
  Eigen::MatrixXd L(k, p_);
  Eigen::VectorXd l(k);
  if (k > 0) {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(M);
    // LICQ: the Gram matrix of the active rows (in the H^-1 metric) must be well conditioned.
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-11)) return false;
    if ((ldlt.vectorD().array() <= 0).any()) return false;
    L = -ldlt.solve(rhsL);
    l = -ldlt.solve(rhsl);
    // A multiplier that is identically zero (or negative) leaves no interior where the row is
    // strictly active: the region is that of the set without the row (weakly active everywhere).
    const double scale = 1.0 + std::max(L.cwiseAbs().maxCoeff(), l.cwiseAbs().maxCoeff());
    for (int a = 0; a < k; ++a)
      if (L.row(a).norm() <= 1e-11 * scale && l(a) <= 1e-11 * scale) return false;
  }
  // z = -H^-1 (f + F s + A_S' lambda)
  out.K = -HiF_;
  out.k = -Hif_;
  for (int a = 0; a < k; ++a) {
    out.K -= HiAt_.col(S[a]) * L.row(a);
    out.k -= HiAt_.col(S[a]) * l(a);
  }
  const int rows = m_ + 2 * p_;
  out.A.resize(rows, p_);
  out.b.resize(rows);
  out.tags.assign(static_cast<std::size_t>(rows), 0);
  std::vector<char> in(static_cast<std::size_t>(m_), 0);
  for (int a = 0; a < k; ++a) in[S[a]] = 1;
  int r = 0;
  for (int a = 0; a < k; ++a) {  // lambda_a(s) >= 0  <=>  -L_a s <= l_a
    out.A.row(r) = -L.row(a);
    out.b(r) = l(a);
    out.tags[r++] = m_ + S[a];
  }
  for (int i = 0; i < m_; ++i) {
    if (in[i]) continue;
    // A_i z(s) = -(AHiF_i + G_iS L) s - (AHif_i + G_iS l)  <=  b_i + B_i s
    Eigen::RowVectorXd Ai = -AHiF_.row(i) - P_.B.row(i);
    double bi = P_.b(i) + AHif_(i);
    for (int a = 0; a < k; ++a) {
      Ai -= G_(i, S[a]) * L.row(a);
      bi += G_(i, S[a]) * l(a);
    }
    out.A.row(r) = Ai;
    out.b(r) = bi;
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
