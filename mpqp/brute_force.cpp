#include "mpqp/brute_force.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "mpqp/critical_region.hpp"
#include "mpqp/duplicate_rows.hpp"
#include "mpqp/exact_lp.hpp"
#include "mpqp/exact_region.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

namespace {

// The solver's rule (critical_region.hpp) with the solver's tolerances (tolerances.hpp): a
// lexicographic coefficient is zero below tol::kLexZero, a row of the critical region is
// identically zero below tol::kTightRowAbs + tol::kTightRowRel (the terms that cancel in it).

// The enumeration computes in long double (64-bit mantissa, against the solver's double with
// refinement): a set whose inactive row is nearly identically tight (a row of norm 1e-8 in s
// after the cancellation in A_i K - B_i, near-parallel limits of random air-path problems) has
// that row's direction right only to 1e-16 / 1e-8 in double: enough to move a sliver's facet
// and give a region to a set that is optimal nowhere (docs/mpqp_degeneracy.md, "The
// independent count").
using Real = long double;
using MatR = Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>;
using RowR = Eigen::Matrix<Real, 1, Eigen::Dynamic>;

// The KKT solution of the equality-constrained QP on S as affine maps of (s, 1, eps): columns
// 0..p-1 the parameter, p the constant, p+1+a the lexicographic perturbation eps_a of the a-th
// active row's right-hand side (unit-norm rows), solved through an SVD of the unit-norm active
// rows A_S = U S V1' (not the solver's QR route): the range and null spaces of A_S keep the
// multiplier of a weak direction that the KKT matrix, squaring its conditioning, drops.
struct KktMaps {
  MatR Z;    // n x (p+1+k): z
  MatR Lam;  // k x (p+1+k): multipliers of the unit-norm active rows
};

// False when A_S has dependent rows (LICQ fails).
bool kkt_maps(const Problem& P, const std::vector<int>& S, KktMaps& out) {
  const int n = P.n(), p = P.p(), k = static_cast<int>(S.size()), cols = p + 1 + k;
  const MatR H = P.H.cast<Real>();
  MatR G = MatR::Zero(n, cols);
  G.leftCols(p) = P.F.cast<Real>();
  G.col(p) = P.f.cast<Real>();
  if (k == 0) {
    out.Z = -H.llt().solve(G);
    out.Lam.resize(0, cols);
    return true;
  }
  MatR AS(k, n), C = MatR::Zero(k, cols);
  for (int a = 0; a < k; ++a) {
    const RowR row = P.A.row(S[a]).cast<Real>();
    const Real w = row.norm();
    if (!(w > 0)) return false;
    AS.row(a) = row / w;
    C.row(a).head(p) = P.B.row(S[a]).cast<Real>() / w;
    C(a, p) = static_cast<Real>(P.b(S[a])) / w;
    C(a, p + 1 + a) = 1.0;
  }
  const Eigen::JacobiSVD<MatR> svd(AS, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto sv = svd.singularValues();
  if (!(sv(k - 1) > tol::kLicqRank * sv(0))) return false;
  const MatR V1 = svd.matrixV().leftCols(k), U = svd.matrixU();
  const MatR Zp = V1 * sv.cwiseInverse().asDiagonal() * U.transpose() * C;
  out.Z = Zp;
  if (k < n) {
    const MatR N = svd.matrixV().rightCols(n - k);
    out.Z -= N * (N.transpose() * H * N).llt().solve(N.transpose() * (H * Zp + G));
  }
  out.Lam = -U * sv.cwiseInverse().asDiagonal() * V1.transpose() * (H * out.Z + G);
  return true;
}

// Whether sum_j coef_j eps^(row_j + 1) > 0 for all small eps > 0: its coefficient of lowest power
// that is not zero is positive.
bool lex_positive(std::vector<std::pair<int, Real>> terms) {
  std::sort(terms.begin(), terms.end());
  Real size = 0.0;
  for (const auto& t : terms) size = std::max(size, std::abs(t.second));
  const Real tol = tol::kLexZero * (1.0 + size);
  for (const auto& t : terms)
    if (std::abs(t.second) > tol) return t.second > 0;
  return false;
}

// The unit rows of a candidate's critical region in s, or none (`empty`) when the set is not the
// lexicographically optimal set anywhere.
struct CandidateRows {
  bool singular = false, empty = false;
  // A quantity (multiplier or slack, as an affine map of s) neither clearly zero nor clearly not:
  // its size relative to the terms that cancel in it lies in [tol::kClearZero, tol::kClearNonzero].
  bool unclear = false;
  Eigen::MatrixXd A;  // Chebyshev LP rows in (s, radius): a s + |a| r <= b
  Eigen::VectorXd b;
};

// Appends the row a s <= b (unless it is identically satisfied) normalised for the Chebyshev LP;
// false for an identically violated one.
bool push_row(const RowR& a, Real b, Real zero, std::vector<Eigen::RowVectorXd>& A,
              std::vector<double>& rhs) {
  const Real nrm = a.norm();
  if (nrm <= zero) return b >= -zero;
  Eigen::RowVectorXd r(a.size() + 1);
  r << (a / nrm).cast<double>(), 1.0;
  A.push_back(r);
  rhs.push_back(static_cast<double>(b / nrm));
  return true;
}

// The critical region of S under the lexicographic perturbation b_i/|A_i| -> b_i/|A_i| +
// eps^(i+1) (the rule of critical_region.hpp, coded again here): a multiplier or a slack that is
// identically zero in s must be lexicographically positive, and then gives no row; otherwise S is
// optimal nowhere. Dependent rows are never all tight under the perturbation (a combination with
// zero left-hand side would need a polynomial in eps to vanish), so a set failing LICQ has no
// region of its own: each point of its unperturbed region lies in one of its independent subsets'.
CandidateRows candidate_rows(const Problem& P, const std::vector<int>& S) {
  CandidateRows out;
  KktMaps km;
  if (!kkt_maps(P, S, km)) {
    out.singular = true;
    return out;
  }
  const int m = P.m(), p = P.p(), k = static_cast<int>(S.size());
  std::vector<Eigen::RowVectorXd> A;
  std::vector<double> rhs;
  const Real lam_size = 1.0 + (k > 0 ? km.Lam.leftCols(p + 1).cwiseAbs().maxCoeff() : 0.0);
  for (int a = 0; a < k; ++a) {  // lambda_a >= 0  <=>  -L_a s <= l_a
    const RowR L = km.Lam.row(a).head(p);
    const Real l = km.Lam(a, p), zero = tol::kZeroMultiplier * lam_size;
    const Real size = std::max(L.norm(), std::abs(l)) / lam_size;
    out.unclear = out.unclear || (size >= tol::kClearZero && size <= tol::kClearNonzero);
    if (L.norm() <= zero && std::abs(l) <= zero) {
      std::vector<std::pair<int, Real>> terms;
      for (int c = 0; c < k; ++c) terms.emplace_back(S[c], km.Lam(a, p + 1 + c));
      out.empty = !lex_positive(terms);
      if (out.empty) return out;
      continue;
    }
    if (!push_row(-L, l, zero, A, rhs)) return out.empty = true, out;
  }
  const MatR K = km.Z.leftCols(p);
  const Eigen::Matrix<Real, Eigen::Dynamic, 1> kk = km.Z.col(p);
  std::vector<char> in(static_cast<std::size_t>(m), 0);
  for (int i : S) in[i] = 1;
  for (int i = 0; i < m; ++i) {
    if (in[i]) continue;
    const RowR Ai = P.A.row(i).cast<Real>();
    const Real w = Ai.norm();
    const RowR a = Ai * K - P.B.row(i).cast<Real>();
    const Real b = static_cast<Real>(P.b(i)) - Ai.dot(kk);
    const Real zero =
        tol::kTightRowAbs * w +
        tol::kTightRowRel * (w * (K.norm() + kk.norm()) + P.B.row(i).norm() + std::abs(P.b(i)));
    const Real size = std::max(a.norm(), std::abs(b)) * tol::kTightRowRel / zero;
    out.unclear = out.unclear || (size >= tol::kClearZero && size <= tol::kClearNonzero);
    if (w > 0 && a.norm() <= zero && std::abs(b) <= zero) {  // identically tight
      std::vector<std::pair<int, Real>> terms{{i, 1.0}};     // its own eps, then the active rows'
      const RowR slope = (Ai / w) * km.Z.rightCols(k);
      for (int c = 0; c < k; ++c) terms.emplace_back(S[c], -slope(c));
      out.empty = !lex_positive(terms);
      if (out.empty) return out;
      continue;
    }
    if (!push_row(a, b, tol::kZeroLpRow, A, rhs)) return out.empty = true, out;
  }
  for (int q = 0; q < p; ++q) {
    RowR e = RowR::Zero(p);
    e(q) = 1.0;
    push_row(e, 1.0, 0.0, A, rhs);
    push_row(-e, 1.0, 0.0, A, rhs);
  }
  out.A.resize(static_cast<Eigen::Index>(A.size()), p + 1);
  out.b.resize(out.A.rows());
  for (std::size_t r = 0; r < A.size(); ++r) {
    out.A.row(static_cast<Eigen::Index>(r)) = A[r];
    out.b(static_cast<Eigen::Index>(r)) = rhs[r];
  }
  return out;
}

// All subsets of size <= kmax of the m rows, in lexicographic order of their index lists.
std::vector<std::vector<int>> candidate_sets(const Problem& P0, int m, int kmax,
                                             long max_candidates) {
  std::vector<std::vector<int>> cands{{}};
  for (std::size_t at = 0; at < cands.size(); ++at) {
    const std::vector<int> base = cands[at];
    if (static_cast<int>(base.size()) == kmax) continue;
    for (int i = base.empty() ? 0 : base.back() + 1; i < m; ++i) {
      std::vector<int> c = base;
      c.push_back(i);
      cands.push_back(std::move(c));
      if (static_cast<long>(cands.size()) > max_candidates)
        throw InputError((P0.name.empty() ? std::string("problem") : P0.name) +
                         ": brute-force enumeration: more than " + std::to_string(max_candidates) +
                         " candidate active sets (too large a problem)");
    }
  }
  return cands;
}

// The exact verdict on a set the long-double route cannot call: kept when its Chebyshev radius
// exceeds min_radius (the exact bounds decide, the float radius between them). `ball` keeps the
// float centre (the exact route gives none); `singular` is set for exactly dependent rows.
char exact_keeps(const Problem& P, const std::vector<int>& S, double min_radius, Ball& ball,
                 char& singular) {
  const ExactRegion x = exact_region(P, S);
  singular = x.verdict == ExactRegionVerdict::Dependent;
  if (x.verdict != ExactRegionVerdict::Interior) return 0;
  if (x.radius_lower > min_radius) {
    ball.radius = std::max(ball.radius, x.radius_lower);
    return 1;
  }
  return x.radius_upper >= min_radius && ball.radius > min_radius;
}

// Every candidate's verdict: kept (radius above min_radius), with its Chebyshev ball.
struct Enumerated {
  ScaledProblem SP;                     // without the duplicate rows (as the solver)
  std::vector<std::vector<int>> cands;  // in the problem's own row indices
  std::vector<char> keep, singular, exact;
  std::vector<Ball> balls;
};

// `float_margin` < 0: CGAL decides every candidate; otherwise the float Chebyshev radius decides
// when it is more than float_margin away from min_radius, CGAL in between.
Enumerated enumerate(const Problem& P0, double min_radius, int max_size, long max_candidates,
                     unsigned threads, double float_margin) {
  // Duplicate rows (positive multiples of an earlier row) go first, as in the solver: under the
  // perturbation they would be distinct rows, and only the first of each group names the region.
  std::vector<int> kept;
  Enumerated e{scale_to_unit_box(without_duplicate_rows(P0, kept)), {}, {}, {}, {}, {}};
  const Problem& P = e.SP.P;
  const int p = P.p();
  const int kmax = std::min(P.m(), max_size < 0 ? P.n() : max_size);
  e.cands = candidate_sets(P0, P.m(), kmax, max_candidates);
  const std::size_t nc = e.cands.size();
  e.keep.assign(nc, 0);
  e.singular.assign(nc, 0);
  e.exact.assign(nc, 0);
  e.balls.assign(nc, Ball{});
  parallel_for(
      nc,
      [&](std::size_t c) {
        const CandidateRows cr = candidate_rows(P, e.cands[c]);
        e.singular[c] = cr.singular;
        if (cr.singular) return;
        if (!cr.empty)
          e.balls[c] = chebyshev_ball(cr.A.leftCols(p), cr.b, Eigen::VectorXd::Zero(p), 10.0);
        if (cr.unclear || (!cr.empty && std::abs(e.balls[c].radius) < tol::kUnclearRadius)) {
          e.exact[c] = 1;
          e.keep[c] = exact_keeps(P, e.cands[c], min_radius, e.balls[c], e.singular[c]);
          return;
        }
        if (cr.empty) return;
        if (float_margin >= 0 && e.balls[c].radius > min_radius + float_margin) {
          e.keep[c] = 1;
          return;
        }
        if (float_margin >= 0 && e.balls[c].radius < min_radius - float_margin) return;
        e.exact[c] = 1;
        std::vector<int> rows(static_cast<std::size_t>(cr.A.rows()));
        for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
        Eigen::VectorXd cvec = Eigen::VectorXd::Zero(p + 1);
        cvec(p) = 1.0;
        e.keep[c] = exact_max_compare(cr.A, cr.b, rows, cvec, min_radius) == ExactLpAnswer::Above;
      },
      threads);
  for (auto& c : e.cands)
    for (int& i : c) i = kept[static_cast<std::size_t>(i)];
  return e;
}

}  // namespace

BruteForceResult enumerate_regions(const Problem& P0, double min_radius, int max_size,
                                   long max_candidates) {
  const Enumerated e = enumerate(P0, min_radius, max_size, max_candidates, 0, -1.0);
  BruteForceResult out;
  out.candidates = static_cast<long>(e.cands.size());
  for (std::size_t c = 0; c < e.cands.size(); ++c) {
    if (e.keep[c]) out.active_sets.push_back(e.cands[c]);
    out.licq_failures += e.singular[c];
  }
  return out;
}

BruteForceBalls enumerate_region_balls(const Problem& P0, double min_radius, int max_size,
                                       long max_candidates, unsigned threads) {
  const Enumerated e =
      enumerate(P0, min_radius, max_size, max_candidates, threads, tol::kFloatRadiusMargin);
  BruteForceBalls out;
  out.candidates = static_cast<long>(e.cands.size());
  for (std::size_t c = 0; c < e.cands.size(); ++c) {
    out.licq_failures += e.singular[c];
    out.exact_lps += e.exact[c];
    if (!e.keep[c]) continue;
    BruteForceBall r;
    r.active = e.cands[c];
    r.centre = e.SP.center + e.SP.halfwidth.cwiseProduct(e.balls[c].center);
    r.radius = std::max(0.0, e.balls[c].radius);
    out.regions.push_back(std::move(r));
  }
  return out;
}

}  // namespace empc::mpqp
