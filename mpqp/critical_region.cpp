#include "mpqp/critical_region.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "mpqp/lp.hpp"

namespace empc::mpqp {
namespace {

// A sum of products accumulated as in twice the working precision (Ogita, Rump and Oishi's
// Dot2, with Dekker's product through Veltkamp's split so that no fused multiply-add is needed).
struct Dot2 {
  double s = 0.0, c = 0.0;
  static void split(double x, double& hi, double& lo) {
    const double t = 134217729.0 * x;  // 2^27 + 1
    hi = t - (t - x);
    lo = x - hi;
  }
  void add(double x, double y) {
    const double h = x * y;
    double xh, xl, yh, yl;
    split(x, xh, xl);
    split(y, yh, yl);
    const double e = ((xh * yh - h) + xh * yl + xl * yh) + xl * yl;
    const double t = s + h, z = t - s;
    c += ((s - (t - z)) + (h - z)) + e;
    s = t;
  }
  double value() const { return s + c; }
};

}  // namespace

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
  // Affine maps of s are kept as n x (p+1+k) matrices [linear part, constant, perturbation]: the
  // last k columns are the derivatives with respect to the lexicographic perturbation
  // b_i/|A_i| + eps^(i+1) of the active rows (see the header), which decide the rows whose
  // condition is identically tight.
  // Equality-constrained QP on the active rows (unit-norm), solved through a QR factorization of
  // A_S' instead of the Gram matrix A_S H^-1 A_S': with a slack weight 1e4..1e5 times the move
  // weights, the Gram matrix squares a condition number of ~1e7 into one beyond 1e11 on sets that
  // satisfy LICQ with margin (two soft limits whose rows differ in one small coefficient), which
  // a Gram-based test rejected and whose multipliers it computed with ~1e-5 relative error.
  const int cols = p_ + 1 + k;
  Eigen::MatrixXd G(n_, cols);
  G.leftCols(p_ + 1) = G_;
  G.rightCols(k).setZero();
  Eigen::MatrixXd Z(n_, cols), Lam(k, cols);
  std::vector<char> zero_multiplier(static_cast<std::size_t>(k), 0);
  if (k == 0) {
    Z = -llt_.solve(G);
  } else {
    Eigen::MatrixXd AS(k, n_), C(k, cols);
    for (int a = 0; a < k; ++a) {
      const double w = P_.A.row(S[a]).norm();
      if (!(w > 0)) return false;
      AS.row(a) = P_.A.row(S[a]) / w;
      C.row(a).head(p_ + 1) << P_.B.row(S[a]) / w, P_.b(S[a]) / w;
      C.row(a).tail(k).setZero();
      C(a, p_ + 1 + a) = 1.0;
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
    const Eigen::MatrixXd Q1 = Q.leftCols(k);
    Eigen::MatrixXd N;
    Eigen::LLT<Eigen::MatrixXd> red;
    if (k < n_) {  // minimise over the null space N of A_S: z = Zp + N w
      N = Q.rightCols(n_ - k);
      red.compute(N.transpose() * P_.H * N);
    }
    // (Gx, Cx) -> (Zx, Lx) with H Zx + Gx + A_S' Lx = 0, A_S Zx = Cx (linear in both).
    auto solve = [&](const Eigen::MatrixXd& Gx, const Eigen::MatrixXd& Cx, Eigen::MatrixXd& Zx,
                     Eigen::MatrixXd& Lx) {
      const Eigen::MatrixXd Zp =
          Q1 * R1.transpose().triangularView<Eigen::Lower>().solve(perm.transpose() * Cx);
      Zx = Zp;
      if (k < n_) Zx -= N * red.solve(N.transpose() * (P_.H * Zp + Gx));
      // Multipliers: A_S' lambda = -(H z + g)  <=>  R1 P' lambda = -Q1' (H z + g).
      Lx = perm * R1.triangularView<Eigen::Upper>().solve(-Q1.transpose() * (P_.H * Zx + Gx));
    };
    solve(G, C, Z, Lam);
    // Iterative refinement of the law and the multipliers (columns s and 1; the perturbation
    // columns only decide signs), with the residuals of the original rows computed in twice the
    // working precision. Slivers of nearly dependent active rows (singular values down to 1e-7)
    // have laws with |K| up to 3e7; solved once in double, such a law was right at the region's
    // centre but off by up to 2.7e-4 (against CGAL's exact QP) at its facets 0.1 to 1 away, which
    // the continuity check saw as jumps to the neighbour. The correction is solved with the same
    // factorisation; the residual in double would be rounding noise of size 1e-16 |A| |Z|.
    const int c1 = p_ + 1;
    Eigen::VectorXd wS(k);
    for (int a = 0; a < k; ++a) wS(a) = P_.A.row(S[a]).norm();
    Eigen::MatrixXd ell = wS.cwiseInverse().asDiagonal() * Lam.leftCols(c1);  // original rows
    Eigen::MatrixXd Rg(n_, cols), Rc(k, cols), dZ, dL;
    Rg.rightCols(k).setZero();
    Rc.rightCols(k).setZero();
    for (int it = 0; it < 3; ++it) {
      for (int j = 0; j < c1; ++j) {
        for (int i = 0; i < n_; ++i) {  // -(g + H z + A_S' ell)
          Dot2 d;
          d.add(G(i, j), 1.0);
          for (int l = 0; l < n_; ++l) d.add(P_.H(i, l), Z(l, j));
          for (int a = 0; a < k; ++a) d.add(P_.A(S[a], i), ell(a, j));
          Rg(i, j) = -d.value();
        }
        for (int a = 0; a < k; ++a) {  // (c - A_S z) / |A_S|
          Dot2 d;
          d.add(j < p_ ? P_.B(S[a], j) : P_.b(S[a]), 1.0);
          for (int l = 0; l < n_; ++l) d.add(P_.A(S[a], l), -Z(l, j));
          Rc(a, j) = d.value() / wS(a);
        }
      }
      solve(-Rg, Rc, dZ, dL);
      Z.leftCols(c1) += dZ.leftCols(c1);
      ell += wS.cwiseInverse().asDiagonal() * dL.leftCols(c1);
      if (dZ.leftCols(c1).cwiseAbs().maxCoeff() <=
          1e-15 * (1.0 + Z.leftCols(c1).cwiseAbs().maxCoeff()))
        break;
    }
    Lam.leftCols(c1) = wS.asDiagonal() * ell;
    // A multiplier that is identically zero leaves no interior where the row is strictly active
    // unless the perturbation makes it positive: lexicographically, the first non-zero
    // derivative (in row order) must be positive; otherwise the region belongs to the set
    // without the row. An identically negative one leaves nothing.
    const double scale = 1.0 + Lam.leftCols(p_ + 1).cwiseAbs().maxCoeff();
    for (int a = 0; a < k; ++a) {
      if (Lam.row(a).head(p_).norm() > 1e-11 * scale || Lam(a, p_) > 1e-11 * scale) continue;
      if (Lam(a, p_) < -1e-11 * scale) return false;
      if (!lex_positive(S, Lam.row(a).tail(k), -1, 0.0)) return false;
      zero_multiplier[static_cast<std::size_t>(a)] = 1;  // no row: it holds everywhere
    }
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
    if (zero_multiplier[static_cast<std::size_t>(a)]) continue;
    out.A.row(r) = -Lam.row(a).head(p_);
    out.b(r) = Lam(a, p_);
    out.tags[r++] = m_ + S[a];
  }
  for (int i = 0; i < m_; ++i) {
    if (in[i]) continue;
    // A_i z(s) = A_i K s + A_i k  <=  b_i + B_i s
    out.A.row(r) = P_.A.row(i) * out.K - P_.B.row(i);
    out.b(r) = P_.b(i) - P_.A.row(i).dot(out.k);
    // Identically tight (a row linearly dependent on the active ones, right-hand side included,
    // e.g. the soft limits of one state at later steps once the moves have ended): the
    // perturbation decides whether the set keeps it satisfied; the region's rows do not.
    // The test is relative to the size of the terms that cancel: A_i K - B_i carries rounding of
    // about 1e-16 |A_i| |K| times the conditioning of the solve; with n = 7 and |K| ~ 450 it
    // was 1.1e-10 to 1.8e-10 (a row exactly dependent on seven active ones), past the absolute
    // 1e-10 used before, so a zero row was kept, normalised
    // into a hyperplane of arbitrary direction, and cut the region (overlaps, a facet without
    // neighbour and jumps on the 3-block tracking MPC).
    const double w = P_.A.row(i).norm();
    const double tol =
        w * (1e-10 + 1e-11 * (out.K.norm() + out.k.norm() +
                              (P_.B.row(i).norm() + std::abs(P_.b(i))) / std::max(w, 1e-300)));
    if (w > 0 && out.A.row(r).norm() <= tol && std::abs(out.b(r)) <= tol) {
      const Eigen::RowVectorXd slack = (P_.A.row(i) / w) * Z.rightCols(k);
      if (!lex_positive(S, -slack, i, 1.0)) return false;
      continue;  // a zero row: nothing to keep
    }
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
  out.A.conservativeResize(r, Eigen::NoChange);
  out.b.conservativeResize(r);
  out.tags.resize(static_cast<std::size_t>(r));
  return normalize_rows(out.A, out.b, out.tags);
}

bool RegionBuilder::lex_positive(const std::vector<int>& S, const Eigen::RowVectorXd& coef,
                                 int extra, double extra_coef) {
  // The coefficients of eps^(j+1), j the row index: S[a] carries coef(a), `extra` extra_coef.
  // Both lists are ascending, so merging them visits the powers of eps in increasing order.
  const double tol = 1e-9 * (1.0 + (coef.size() > 0 ? coef.cwiseAbs().maxCoeff() : 0.0));
  std::size_t a = 0;
  const std::size_t k = S.size();
  bool extra_done = extra < 0;
  while (a < k || !extra_done) {
    double c;
    if (!extra_done && (a == k || extra < S[a])) {
      c = extra_coef;
      extra_done = true;
    } else {
      c = coef(static_cast<Eigen::Index>(a));
      ++a;
    }
    if (c > tol) return true;
    if (c < -tol) return false;
  }
  return false;
}

}  // namespace empc::mpqp
