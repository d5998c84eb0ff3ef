#include "mpqp/exact_region.hpp"

// CGAL's headers are heavy: they are included here only.
#include <CGAL/Gmpq.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace empc::mpqp {
namespace {

using Q = CGAL::Gmpq;
using MatQ = std::vector<std::vector<Q>>;  // rows

// Solves M X = R in place by Gaussian elimination (exact pivots); false when M is singular.
bool solve_exact(MatQ M, MatQ& R) {
  const std::size_t d = M.size(), c = R.empty() ? 0 : R[0].size();
  for (std::size_t j = 0; j < d; ++j) {
    std::size_t piv = j;
    while (piv < d && M[piv][j] == 0) ++piv;
    if (piv == d) return false;
    std::swap(M[j], M[piv]);
    std::swap(R[j], R[piv]);
    for (std::size_t i = 0; i < d; ++i) {
      if (i == j || M[i][j] == 0) continue;
      const Q f = M[i][j] / M[j][j];
      for (std::size_t l = j; l < d; ++l) M[i][l] -= f * M[j][l];
      for (std::size_t l = 0; l < c; ++l) R[i][l] -= f * R[j][l];
    }
  }
  for (std::size_t j = 0; j < d; ++j)
    for (std::size_t l = 0; l < c; ++l) R[j][l] /= M[j][j];
  return true;
}

// The sign of sum_c coef[c] eps^(rows[c]+1) for small eps > 0 (rows distinct): +1, -1 or 0.
int lex_sign(std::vector<std::pair<int, Q>> terms) {
  std::sort(terms.begin(), terms.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& t : terms)
    if (t.second != 0) return t.second > 0 ? 1 : -1;
  return 0;
}

// The KKT maps of S: rows 0..n-1 z, n..n+k-1 lambda; columns 0..p-1 s, p the constant, p+1+a the
// perturbation of the a-th active row. False when the active rows are dependent.
bool kkt_exact(const Problem& P, const std::vector<int>& S, MatQ& X) {
  const int n = P.n(), p = P.p(), k = static_cast<int>(S.size()), d = n + k;
  MatQ M(d, std::vector<Q>(d, Q(0)));
  X.assign(d, std::vector<Q>(p + 1 + k, Q(0)));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M[i][j] = Q(P.H(i, j));
    for (int q = 0; q < p; ++q) X[i][q] = -Q(P.F(i, q));
    X[i][p] = -Q(P.f(i));
  }
  for (int a = 0; a < k; ++a) {
    for (int j = 0; j < n; ++j) M[n + a][j] = M[j][n + a] = Q(P.A(S[a], j));
    for (int q = 0; q < p; ++q) X[n + a][q] = Q(P.B(S[a], q));
    X[n + a][p] = Q(P.b(S[a]));
    X[n + a][p + 1 + a] = Q(1);
  }
  return solve_exact(std::move(M), X);
}

struct RowsQ {
  MatQ a;  // a s <= b
  std::vector<Q> b;
  std::vector<int> tags;  // as in critical_region.hpp
};

// The region's rows by the rule; NotOptimal (verdict) when an identically zero quantity is
// lexicographically negative.
ExactRegionVerdict region_rows_exact(const Problem& P, const std::vector<int>& S, const MatQ& X,
                                     RowsQ& out) {
  const int n = P.n(), m = P.m(), p = P.p(), k = static_cast<int>(S.size());
  // value(s) = lin s + c >= 0, with eps coefficients `eps` (row index, coefficient).
  auto add = [&](std::vector<Q> lin, const Q& c, std::vector<std::pair<int, Q>> eps, int tag) {
    bool zero = c == 0;
    for (const Q& v : lin) zero = zero && v == 0;
    if (!zero) {
      for (Q& v : lin) v = -v;
      out.a.push_back(std::move(lin));
      out.b.push_back(c);
      out.tags.push_back(tag);
      return true;
    }
    return lex_sign(std::move(eps)) > 0;
  };
  std::vector<char> in(static_cast<std::size_t>(m), 0);
  for (int i : S) in[i] = 1;
  for (int a = 0; a < k; ++a) {
    std::vector<Q> lin(X[n + a].begin(), X[n + a].begin() + p);
    std::vector<std::pair<int, Q>> eps;
    for (int c = 0; c < k; ++c) eps.emplace_back(S[c], X[n + a][p + 1 + c]);
    if (!add(std::move(lin), X[n + a][p], std::move(eps), m + S[a]))
      return ExactRegionVerdict::NotOptimal;
  }
  for (int i = 0; i < m; ++i) {
    if (in[i]) continue;
    std::vector<Q> lin(p);  // slack = b_i + B_i s - A_i z(s)
    Q c(P.b(i));
    std::vector<std::pair<int, Q>> eps{{i, Q(1)}};
    for (int q = 0; q < p; ++q) lin[q] = Q(P.B(i, q));
    for (int c2 = 0; c2 < k; ++c2) eps.emplace_back(S[c2], Q(0));
    for (int j = 0; j < n; ++j) {
      if (P.A(i, j) == 0.0) continue;
      const Q aij(P.A(i, j));
      for (int q = 0; q < p; ++q) lin[q] -= aij * X[j][q];
      c -= aij * X[j][p];
      for (int c2 = 0; c2 < k; ++c2) eps[1 + c2].second -= aij * X[j][p + 1 + c2];
    }
    if (!add(std::move(lin), c, std::move(eps), i)) return ExactRegionVerdict::NotOptimal;
  }
  return ExactRegionVerdict::Interior;
}

// max t s.t. a_r s + |a_r|_1 t <= b_r, theta_lb <= s (+/- t) <= theta_ub, t <= 1: exactly.
Q inscribed_exact(const Problem& P, const RowsQ& R) {
  const int p = P.p();
  CGAL::Quadratic_program<Q> lp(CGAL::SMALLER, false, Q(0), false, Q(0));
  int r = 0;
  for (std::size_t i = 0; i < R.a.size(); ++i, ++r) {
    Q l1(0);
    for (int q = 0; q < p; ++q) {
      if (R.a[i][q] != 0) lp.set_a(q, r, R.a[i][q]);
      l1 += R.a[i][q] < 0 ? -R.a[i][q] : R.a[i][q];
    }
    lp.set_a(p, r, l1);
    lp.set_b(r, R.b[i]);
  }
  for (int q = 0; q < p; ++q) {
    lp.set_a(q, r, Q(1));
    lp.set_a(p, r, Q(1));
    lp.set_b(r++, Q(P.theta_ub(q)));
    lp.set_a(q, r, Q(-1));
    lp.set_a(p, r, Q(1));
    lp.set_b(r++, -Q(P.theta_lb(q)));
  }
  lp.set_a(p, r, Q(1));
  lp.set_b(r, Q(1));
  lp.set_c(p, Q(-1));
  const auto sol = CGAL::solve_linear_program(lp, Q());
  if (sol.is_infeasible()) return Q(-1);
  const auto v = sol.objective_value();  // min -t
  return -Q(v.numerator()) / Q(v.denominator());
}

// The rows and the law rounded to double, the rows unit-norm, the box rows appended; constant
// rows (no s in them: satisfied, since the region has an interior) are left out. False (and `out`
// emptied) when a row overflows the doubles.
bool round_rows(const Problem& P, const RowsQ& R, const MatQ& X, RegionRows& out) {
  const int n = P.n(), m = P.m(), p = P.p();
  const int rows = static_cast<int>(R.a.size());
  out.A.resize(rows + 2 * p, p);
  out.b.resize(rows + 2 * p);
  out.tags.assign(static_cast<std::size_t>(rows + 2 * p), 0);
  int nr = 0;
  for (int r = 0; r < rows; ++r) {
    for (int q = 0; q < p; ++q) out.A(nr, q) = CGAL::to_double(R.a[r][q]);
    const double w = out.A.row(nr).norm();
    if (!std::isfinite(w)) {
      out = RegionRows{};
      return false;
    }
    if (!(w > 0)) continue;
    out.A.row(nr) /= w;
    out.b(nr) = CGAL::to_double(R.b[r]) / w;
    out.tags[nr++] = R.tags[r];
  }
  out.A.conservativeResize(nr + 2 * p, Eigen::NoChange);
  out.b.conservativeResize(nr + 2 * p);
  out.tags.resize(static_cast<std::size_t>(nr + 2 * p));
  for (int q = 0; q < p; ++q) {
    out.A.row(nr + 2 * q).setZero();
    out.A(nr + 2 * q, q) = 1.0;
    out.b(nr + 2 * q) = 1.0;
    out.tags[nr + 2 * q] = 2 * m + q;
    out.A.row(nr + 2 * q + 1).setZero();
    out.A(nr + 2 * q + 1, q) = -1.0;
    out.b(nr + 2 * q + 1) = 1.0;
    out.tags[nr + 2 * q + 1] = 2 * m + p + q;
  }
  out.K.resize(n, p);
  out.k.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int q = 0; q < p; ++q) out.K(i, q) = CGAL::to_double(X[i][q]);
    out.k(i) = CGAL::to_double(X[i][p]);
  }
  return true;
}

}  // namespace

ExactRegion exact_region(const Problem& P, const std::vector<int>& S, RegionRows* rows) {
  ExactRegion out;
  MatQ X;
  if (!kkt_exact(P, S, X)) {
    out.verdict = ExactRegionVerdict::Dependent;
    return out;
  }
  RowsQ R;
  out.verdict = region_rows_exact(P, S, X, R);
  if (out.verdict == ExactRegionVerdict::NotOptimal) return out;
  const Q t = inscribed_exact(P, R);
  if (!(t > 0)) {
    out.verdict = ExactRegionVerdict::Empty;
    return out;
  }
  out.radius_lower = CGAL::to_double(t);
  out.radius_upper = std::sqrt(static_cast<double>(P.p())) * out.radius_lower;
  if (rows) (void)round_rows(P, R, X, *rows);
  return out;
}

}  // namespace empc::mpqp
