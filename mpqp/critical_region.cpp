#include "mpqp/critical_region.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/tolerances.hpp"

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

// The active rows' KKT solve: A_S' P = Q1 R1 (column-pivoted QR of the unit active rows), and
// the Cholesky factor of N'HN on the null space N of A_S when k < n.
struct ActiveKkt {
  int k = 0, n = 0;
  Eigen::MatrixXd Q1, R1, N;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd>::PermutationType perm;
  Eigen::LLT<Eigen::MatrixXd> red;

  // (Gx, Cx) -> (Zx, Lx) with H Zx + Gx + A_S' Lx = 0, A_S Zx = Cx (linear in both).
  void solve(const Eigen::MatrixXd& H, const Eigen::MatrixXd& Gx, const Eigen::MatrixXd& Cx,
             Eigen::MatrixXd& Zx, Eigen::MatrixXd& Lx) const {
    // A_S z = C  <=>  R1' Q1' z = P' C; minimise over the null space: z = Zp + N w.
    const Eigen::MatrixXd Zp =
        Q1 * R1.transpose().triangularView<Eigen::Lower>().solve(perm.transpose() * Cx);
    Zx = Zp;
    if (k < n) Zx -= N * red.solve(N.transpose() * (H * Zp + Gx));
    // Multipliers: A_S' lambda = -(H z + g)  <=>  R1 P' lambda = -Q1' (H z + g).
    Lx = perm * R1.triangularView<Eigen::Upper>().solve(-Q1.transpose() * (H * Zx + Gx));
  }
};

// Factors the k unit active rows AS (k x n) for ActiveKkt::solve. False when LICQ fails: the
// rows must be linearly independent, decided on their own geometry (column-pivoted QR of A_S'),
// independently of the scaling of H.
bool factor_active(const Eigen::MatrixXd& AS, const Eigen::MatrixXd& H, ActiveKkt& f) {
  const int k = static_cast<int>(AS.rows()), n = static_cast<int>(AS.cols());
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(AS.transpose());
  qr.setThreshold(tol::kLicqRank);
  if (qr.rank() < k) return false;
  const Eigen::MatrixXd Q = qr.householderQ();
  f.k = k;
  f.n = n;
  f.R1 = qr.matrixR().topLeftCorner(k, k).triangularView<Eigen::Upper>();
  f.perm = qr.colsPermutation();
  f.Q1 = Q.leftCols(k);
  if (k < n) {
    f.N = Q.rightCols(n - k);
    f.red.compute(f.N.transpose() * H * f.N);
  }
  return true;
}

// The law Z and the multipliers Lam of the active set S after the first solve, refined.
void refine(const Problem& P, const std::vector<int>& S, const Eigen::MatrixXd& G,
            const ActiveKkt& f, Eigen::MatrixXd& Z, Eigen::MatrixXd& Lam) {
  const int k = static_cast<int>(S.size()), n = P.n(), p = P.p();
  const int cols = static_cast<int>(G.cols());
  // Iterative refinement of the law and the multipliers (columns s and 1; the perturbation
  // columns only decide signs), with the residuals of the original rows computed in twice the
  // working precision. Slivers of nearly dependent active rows have steep laws, and solved once
  // in double such a law is right at the region's centre but not at its facets, where the
  // continuity check sees a jump to the neighbour (figures: docs/mpqp_degeneracy.md). The
  // correction is solved with the same factorisation; the residual in double would be rounding
  // noise of size 1e-16 |A| |Z|.
  const int c1 = p + 1;
  Eigen::VectorXd wS(k);
  for (int a = 0; a < k; ++a) wS(a) = P.A.row(S[a]).norm();
  Eigen::MatrixXd ell = wS.cwiseInverse().asDiagonal() * Lam.leftCols(c1);  // original rows
  Eigen::MatrixXd Rg(n, cols), Rc(k, cols), dZ, dL;
  Rg.rightCols(k).setZero();
  Rc.rightCols(k).setZero();
  for (int it = 0; it < 3; ++it) {
    for (int j = 0; j < c1; ++j) {
      for (int i = 0; i < n; ++i) {  // -(g + H z + A_S' ell)
        Dot2 d;
        d.add(G(i, j), 1.0);
        for (int l = 0; l < n; ++l) d.add(P.H(i, l), Z(l, j));
        for (int a = 0; a < k; ++a) d.add(P.A(S[a], i), ell(a, j));
        Rg(i, j) = -d.value();
      }
      for (int a = 0; a < k; ++a) {  // (c - A_S z) / |A_S|
        Dot2 d;
        d.add(j < p ? P.B(S[a], j) : P.b(S[a]), 1.0);
        for (int l = 0; l < n; ++l) d.add(P.A(S[a], l), -Z(l, j));
        Rc(a, j) = d.value() / wS(a);
      }
    }
    f.solve(P.H, -Rg, Rc, dZ, dL);
    Z.leftCols(c1) += dZ.leftCols(c1);
    ell += wS.cwiseInverse().asDiagonal() * dL.leftCols(c1);
    if (dZ.leftCols(c1).cwiseAbs().maxCoeff() <=
        tol::kRoundoff * (1.0 + Z.leftCols(c1).cwiseAbs().maxCoeff()))
      break;
  }
  Lam.leftCols(c1) = wS.asDiagonal() * ell;
}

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
  } else if (!active_kkt(S, G, Z, Lam) || !zero_multipliers(S, Lam, zero_multiplier)) {
    return false;
  }
  if (!Z.allFinite() || !Lam.allFinite()) return false;
  out.K = Z.leftCols(p_);
  out.k = Z.col(p_);
  return region_rows(S, Z, Lam, zero_multiplier, out);
}

bool RegionBuilder::active_kkt(const std::vector<int>& S, const Eigen::MatrixXd& G,
                               Eigen::MatrixXd& Z, Eigen::MatrixXd& Lam) const {
  const int k = static_cast<int>(S.size()), cols = static_cast<int>(G.cols());
  Eigen::MatrixXd AS(k, n_), C(k, cols);
  for (int a = 0; a < k; ++a) {
    const double w = P_.A.row(S[a]).norm();
    if (!(w > 0)) return false;
    AS.row(a) = P_.A.row(S[a]) / w;
    C.row(a).head(p_ + 1) << P_.B.row(S[a]) / w, P_.b(S[a]) / w;
    C.row(a).tail(k).setZero();
    C(a, p_ + 1 + a) = 1.0;
  }
  ActiveKkt f;
  if (!factor_active(AS, P_.H, f)) return false;
  f.solve(P_.H, G, C, Z, Lam);
  refine(P_, S, G, f, Z, Lam);
  return true;
}

bool RegionBuilder::zero_multipliers(const std::vector<int>& S, const Eigen::MatrixXd& Lam,
                                     std::vector<char>& zero) const {
  const int k = static_cast<int>(S.size());
  // A multiplier that is identically zero leaves no interior where the row is strictly active
  // unless the perturbation makes it positive: lexicographically, the first non-zero
  // derivative (in row order) must be positive; otherwise the region belongs to the set
  // without the row. An identically negative one leaves nothing.
  const double scale = 1.0 + Lam.leftCols(p_ + 1).cwiseAbs().maxCoeff();
  for (int a = 0; a < k; ++a) {
    if (Lam.row(a).head(p_).norm() > tol::kZeroMultiplier * scale ||
        Lam(a, p_) > tol::kZeroMultiplier * scale)
      continue;
    if (Lam(a, p_) < -tol::kZeroMultiplier * scale) return false;
    if (!lex_positive(S, Lam.row(a).tail(k), -1, 0.0)) return false;
    zero[static_cast<std::size_t>(a)] = 1;  // no row: it holds everywhere
  }
  return true;
}

bool RegionBuilder::region_rows(const std::vector<int>& S, const Eigen::MatrixXd& Z,
                                const Eigen::MatrixXd& Lam,
                                const std::vector<char>& zero_multiplier, RegionRows& out) const {
  const int k = static_cast<int>(S.size());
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
    // The test is relative to the size of the terms that cancel (tolerances.hpp, kTightRow*):
    // A_i K - B_i carries rounding of about 1e-16 |A_i| |K| times the conditioning of the solve,
    // and a zero row kept by an absolute test is normalised into a hyperplane of arbitrary
    // direction that cuts the region (docs/mpqp_degeneracy.md, the 3-block tracking MPC).
    const double w = P_.A.row(i).norm();
    const double zero =
        w * (tol::kTightRowAbs + tol::kTightRowRel * (out.K.norm() + out.k.norm() +
                                                      (P_.B.row(i).norm() + std::abs(P_.b(i))) /
                                                          std::max(w, tol::kTinyScale)));
    if (w > 0 && out.A.row(r).norm() <= zero && std::abs(out.b(r)) <= zero) {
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
  const double zero = tol::kLexZero * (1.0 + (coef.size() > 0 ? coef.cwiseAbs().maxCoeff() : 0.0));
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
    if (c > zero) return true;
    if (c < -zero) return false;
  }
  return false;
}

}  // namespace empc::mpqp
