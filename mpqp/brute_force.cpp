#include "mpqp/brute_force.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "mpqp/critical_region.hpp"
#include "mpqp/duplicate_rows.hpp"
#include "mpqp/exact_lp.hpp"
#include "mpqp/lp.hpp"

namespace empc::mpqp {

namespace {

// Critical region of S from the KKT conditions H z + g + A_S' lambda = 0, A_S z = b_S + B_S s,
// solved for the affine maps of s directly (by an SVD of A_S, not the solver's QR route). Returns
// false when A_S has dependent rows.
bool region_rows(const Problem& P, const std::vector<int>& S, Eigen::MatrixXd& A,
                 Eigen::VectorXd& b) {
  const int n = P.n(), m = P.m(), p = P.p(), k = static_cast<int>(S.size());
  Eigen::MatrixXd AS(k, n), BS(k, p);
  Eigen::VectorXd bS(k);
  for (int a = 0; a < k; ++a) {
    AS.row(a) = P.A.row(S[a]);
    BS.row(a) = P.B.row(S[a]);
    bS(a) = P.b(S[a]);
  }
  // The equality-constrained QP through an SVD of the unit-norm active rows A_S = U S V1': the
  // KKT matrix itself squares the conditioning of nearly dependent rows (two soft limits whose
  // rows differ in one small coefficient) and an LU of it drops the multiplier of the weak
  // direction; the range and null spaces of A_S keep it.
  Eigen::MatrixXd sol(n + k, p + 1);  // [K k; L l], multipliers of the unit-norm rows
  Eigen::MatrixXd G(n, p + 1);
  G << P.F, P.f;
  if (k == 0) {
    sol = -P.H.llt().solve(G);
  } else {
    Eigen::MatrixXd C(k, p + 1);
    for (int a = 0; a < k; ++a) {
      const double w = AS.row(a).norm();
      if (!(w > 0)) return false;
      AS.row(a) /= w;
      C.row(a) << BS.row(a) / w, bS(a) / w;
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(AS, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd sv = svd.singularValues();
    if (!(sv(k - 1) > 1e-10 * sv(0))) return false;  // LICQ fails
    const Eigen::MatrixXd V1 = svd.matrixV().leftCols(k), U = svd.matrixU();
    const Eigen::MatrixXd Zp = V1 * sv.cwiseInverse().asDiagonal() * U.transpose() * C;
    Eigen::MatrixXd Z = Zp;
    if (k < n) {
      const Eigen::MatrixXd N = svd.matrixV().rightCols(n - k);
      Z -= N * (N.transpose() * P.H * N).llt().solve(N.transpose() * (P.H * Zp + G));
    }
    sol.topRows(n) = Z;
    sol.bottomRows(k) = -U * sv.cwiseInverse().asDiagonal() * V1.transpose() * (P.H * Z + G);
  }
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs_b;
  std::vector<char> in(static_cast<std::size_t>(m), 0);
  for (int i : S) in[i] = 1;
  const double scale = 1.0 + (k > 0 ? sol.bottomRows(k).cwiseAbs().maxCoeff() : 0.0);
  for (int a = 0; a < k; ++a) {  // lambda >= 0
    rows.push_back(-sol.block(n + a, 0, 1, p));
    rhs_b.push_back(sol(n + a, p));
    // A multiplier identically zero: the row is weakly active on the whole region, which is the
    // region of the set without it (counted there).
    if (rows.back().norm() <= 1e-11 * scale && rhs_b.back() <= 1e-11 * scale) {
      A.resize(0, p + 1);
      b.resize(0);
      return true;
    }
  }
  const Eigen::MatrixXd K = sol.topLeftCorner(n, p);
  const Eigen::VectorXd kk = sol.topRightCorner(n, 1);
  for (int i = 0; i < m; ++i) {
    if (in[i]) continue;
    rows.push_back(P.A.row(i) * K - P.B.row(i));
    rhs_b.push_back(P.b(i) - P.A.row(i).dot(kk));
  }
  for (int q = 0; q < p; ++q) {
    Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(p);
    e(q) = 1.0;
    rows.push_back(e);
    rhs_b.push_back(1.0);
    rows.push_back(-e);
    rhs_b.push_back(1.0);
  }
  A.resize(static_cast<Eigen::Index>(rows.size()), p + 1);
  b.resize(A.rows());
  int r = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double nrm = rows[i].norm();
    if (nrm < 1e-12) {
      if (rhs_b[i] < -1e-12) {  // a violated constant row: the region is empty
        A.resize(0, p + 1);
        b.resize(0);
        return true;
      }
      continue;
    }
    // Chebyshev LP rows in (s, radius): a s + |a| r <= b.
    A.row(r).head(p) = rows[i] / nrm;
    A(r, p) = 1.0;
    b(r) = rhs_b[i] / nrm;
    ++r;
  }
  A.conservativeResize(r, Eigen::NoChange);
  b.conservativeResize(r);
  return true;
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

// A set with a duplicate of an earlier row names the region of the set with that row instead.
bool names_first_rows(const std::vector<int>& set, const std::vector<int>& first) {
  for (int i : set)
    if (first[i] != i) return false;
  return true;
}

// The Chebyshev LP rows of region_rows (columns s, r) back to the region's own unit rows.
Ball region_ball(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int p) {
  return chebyshev_ball(A.leftCols(p), b, Eigen::VectorXd::Zero(p), 10.0);
}

}  // namespace

BruteForceResult enumerate_regions(const Problem& P0, double min_radius, int max_size,
                                   long max_candidates) {
  const ScaledProblem SP = scale_to_unit_box(P0);
  const Problem& P = SP.P;
  const int m = P.m(), p = P.p();
  const int kmax = std::min(m, max_size < 0 ? P.n() : max_size);
  const std::vector<std::vector<int>> cands = candidate_sets(P0, m, kmax, max_candidates);
  BruteForceResult out;
  out.candidates = static_cast<long>(cands.size());
  const std::vector<int> first = first_of_duplicates(P);
  std::vector<char> keep(cands.size(), 0), singular(cands.size(), 0);
  parallel_for(cands.size(), [&](std::size_t c) {
    if (!names_first_rows(cands[c], first)) return;
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
    if (!region_rows(P, cands[c], A, b)) {
      singular[c] = 1;
      return;
    }
    if (A.rows() == 0) return;
    std::vector<int> rows(static_cast<std::size_t>(A.rows()));
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
    Eigen::VectorXd cvec = Eigen::VectorXd::Zero(p + 1);
    cvec(p) = 1.0;
    keep[c] = exact_max_compare(A, b, rows, cvec, min_radius) == ExactLpAnswer::Above;
  });
  for (std::size_t c = 0; c < cands.size(); ++c) {
    if (keep[c]) out.active_sets.push_back(cands[c]);
    out.licq_failures += singular[c];
  }
  return out;
}

BruteForceBalls enumerate_region_balls(const Problem& P0, double min_radius, int max_size,
                                       long max_candidates, unsigned threads) {
  // How far the float Chebyshev radius must be from min_radius to be trusted without CGAL.
  constexpr double kFloatMargin = 1e-9;
  const ScaledProblem SP = scale_to_unit_box(P0);
  const Problem& P = SP.P;
  const int m = P.m(), p = P.p();
  const int kmax = std::min(m, max_size < 0 ? P.n() : max_size);
  const std::vector<std::vector<int>> cands = candidate_sets(P0, m, kmax, max_candidates);
  BruteForceBalls out;
  out.candidates = static_cast<long>(cands.size());
  const std::vector<int> first = first_of_duplicates(P);
  std::vector<char> keep(cands.size(), 0), singular(cands.size(), 0), exact(cands.size(), 0);
  std::vector<Ball> balls(cands.size());
  parallel_for(
      cands.size(),
      [&](std::size_t c) {
        if (!names_first_rows(cands[c], first)) return;
        Eigen::MatrixXd A;
        Eigen::VectorXd b;
        if (!region_rows(P, cands[c], A, b)) {
          singular[c] = 1;
          return;
        }
        if (A.rows() == 0) return;
        balls[c] = region_ball(A, b, p);
        if (balls[c].radius > min_radius + kFloatMargin) {
          keep[c] = 1;
          return;
        }
        if (balls[c].radius < min_radius - kFloatMargin) return;
        exact[c] = 1;
        std::vector<int> rows(static_cast<std::size_t>(A.rows()));
        for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
        Eigen::VectorXd cvec = Eigen::VectorXd::Zero(p + 1);
        cvec(p) = 1.0;
        keep[c] = exact_max_compare(A, b, rows, cvec, min_radius) == ExactLpAnswer::Above;
      },
      threads);
  for (std::size_t c = 0; c < cands.size(); ++c) {
    out.licq_failures += singular[c];
    out.exact_lps += exact[c];
    if (!keep[c]) continue;
    BruteForceBall r;
    r.active = cands[c];
    r.centre = SP.center + SP.halfwidth.cwiseProduct(balls[c].center);
    r.radius = std::max(0.0, balls[c].radius);
    out.regions.push_back(std::move(r));
  }
  return out;
}

}  // namespace empc::mpqp
