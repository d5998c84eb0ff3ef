#include "mpqp/polytope.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "mpqp/exact_lp.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

namespace {

enum : char { kUnknown = 0, kKept = 1, kRedundant = 2 };

struct Shot {
  int row = -1;
  double t = std::numeric_limits<double>::infinity();
  bool tie = false;
};

// First row hit by the ray x0 + t u, t > 0, among rows not known redundant.
Shot shoot(const Eigen::MatrixXd& A, const Eigen::VectorXd& slack0, const std::vector<char>& st,
           const Eigen::VectorXd& u) {
  Shot s;
  double second = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd Au = A * u;
  const double piv = tol::kRayPivot * u.norm();
  for (int i = 0; i < A.rows(); ++i) {
    if (st[i] == kRedundant || Au(i) <= piv) continue;
    const double t = slack0(i) / Au(i);
    if (t < s.t) {
      second = s.t;
      s.t = t;
      s.row = i;
    } else if (t < second) {
      second = t;
    }
  }
  s.tie = second <= s.t * (1.0 + tol::kRayTie) + tol::kRoundoff;
  return s;
}

}  // namespace

Irredundant irredundant_rows(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                             const std::vector<char>& is_box, const Eigen::VectorXd& x0,
                             std::uint64_t seed, double tol) {
  const int m = static_cast<int>(A.rows());
  const int d = static_cast<int>(A.cols());
  Irredundant out;
  std::vector<char> st(static_cast<std::size_t>(m), kUnknown);
  std::vector<char> tied(static_cast<std::size_t>(m), 0);
  std::vector<Eigen::VectorXd> wit(static_cast<std::size_t>(m));
  const Eigen::VectorXd slack0 = b - A * x0;
  // Over the unit box, max a'x = |a|_1: rows that hold on the whole box are redundant.
  for (int i = 0; i < m; ++i)
    if (!is_box[i] && A.row(i).lpNorm<1>() <= b(i) - tol) st[i] = kRedundant;
  auto keep = [&](const Shot& s, const Eigen::VectorXd& u) {
    if (s.row < 0) return;
    if (st[s.row] != kKept) {
      st[s.row] = kKept;
      wit[s.row] = x0 + s.t * u;
      tied[s.row] = s.tie;
    } else if (tied[s.row] && !s.tie) {
      wit[s.row] = x0 + s.t * u;
      tied[s.row] = 0;
    }
  };
  // Sure facets first: rays along the axes and a few random directions.
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  for (int q = 0; q < 2 * d + 2 * d; ++q) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(d);
    if (q < 2 * d) {
      u(q / 2) = (q % 2) ? -1.0 : 1.0;
    } else {
      for (int j = 0; j < d; ++j) u(j) = gauss(rng);
    }
    const Shot s = shoot(A, slack0, st, u);
    if (!s.tie) keep(s, u);
  }
  // Bounding box of the polytope of the rows kept so far (2d small LPs): rows that hold on all
  // of it are redundant, which settles most rows without an LP of their own.
  Eigen::VectorXd mid, half;
  {
    std::vector<int> rows;
    for (int j = 0; j < m; ++j)
      if (st[j] == kKept || is_box[j]) rows.push_back(j);
    Eigen::MatrixXd Al(static_cast<Eigen::Index>(rows.size()), d);
    Eigen::VectorXd bl(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t a = 0; a < rows.size(); ++a) {
      Al.row(static_cast<Eigen::Index>(a)) = A.row(rows[a]);
      bl(static_cast<Eigen::Index>(a)) = b(rows[a]);
    }
    Eigen::VectorXd lo(d), hi(d);
    for (int q = 0; q < d; ++q) {
      Eigen::VectorXd c = Eigen::VectorXd::Zero(d);
      c(q) = -1.0;
      hi(q) = std::min(1.0, solve_lp(c, Al, bl, x0).x(q) + tol);
      c(q) = 1.0;
      lo(q) = std::max(-1.0, solve_lp(c, Al, bl, x0).x(q) - tol);
      out.lps += 2;
    }
    mid = 0.5 * (lo + hi);
    half = 0.5 * (hi - lo);
    for (int i = 0; i < m; ++i)
      if (!is_box[i] && st[i] == kUnknown &&
          A.row(i).dot(mid) + A.row(i).cwiseAbs().dot(half.transpose()) <= b(i) - tol)
        st[i] = kRedundant;
  }
  // Dominance by one kept row j over the bounding box: a_i x = a_j x + (a_i - a_j) x <= b_j +
  // max_box (a_i - a_j) x. The rows of an MPC's constraints at successive steps are nearly
  // parallel, which the bounding box alone does not settle; this does, without an LP.
  std::vector<int> kept_rows;
  auto dominated = [&](int i) {
    for (int j : kept_rows) {
      const Eigen::RowVectorXd dlt = A.row(i) - A.row(j);
      if (b(j) + dlt.dot(mid) + dlt.cwiseAbs().dot(half.transpose()) <= b(i) - tol) return true;
    }
    return false;
  };
  auto refresh_kept = [&] {
    kept_rows.clear();
    for (int j = 0; j < m; ++j)
      if (st[j] == kKept && !is_box[j]) kept_rows.push_back(j);
  };
  refresh_kept();
  for (int i = 0; i < m; ++i)
    if (!is_box[i] && st[i] == kUnknown && dominated(i)) st[i] = kRedundant;
  auto kept_count = [&] {
    int c = 0;
    for (int j = 0; j < m; ++j) c += (st[j] == kKept && !is_box[j]);
    return c;
  };
  // Clarkson: test row i against the rows kept so far (and the box, which bounds the LP).
  auto lp_rows_for = [&](int i) {
    std::vector<int> rows;
    for (int j = 0; j < m; ++j)
      if (j != i && (st[j] == kKept || (is_box[j] && st[j] != kRedundant))) rows.push_back(j);
    return rows;
  };
  // Dual certificates of the LPs that proved a row redundant: a_i = sum_j y_j a_j with y >= 0
  // over the optimal vertex's rows. A row a_k close to a_i is then redundant when
  // sum_j y_j b_j + max over the bounding box of (a_k - sum_j y_j a_j) x <= b_k: the rows of an
  // MPC's constraints at successive steps differ little, so one LP settles a whole run of them.
  struct Certificate {
    std::vector<int> rows;
    Eigen::VectorXd y;
    double yb = 0.0;
    Eigen::RowVectorXd ya;
  };
  std::vector<Certificate> certs;
  auto remember_certificate = [&](const LpResult& lp, const std::vector<int>& rows, int i) {
    if (static_cast<int>(lp.active.size()) != d) return;
    Eigen::MatrixXd AW(d, d);
    Certificate c;
    for (int a = 0; a < d; ++a) {
      const int local = lp.active[a];
      if (local >= static_cast<int>(rows.size())) return;  // the tested row itself
      c.rows.push_back(rows[local]);
      AW.row(a) = A.row(rows[local]);
    }
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(AW.transpose());
    c.y = lu.solve(A.row(i).transpose());
    if (!c.y.allFinite() || (c.y.array() < 0).any()) return;
    c.ya = Eigen::RowVectorXd::Zero(d);
    for (int a = 0; a < d; ++a) {
      c.yb += c.y(a) * b(c.rows[a]);
      c.ya += c.y(a) * A.row(c.rows[a]);
    }
    if (certs.size() >= 8) certs.erase(certs.begin());
    certs.push_back(std::move(c));
  };
  auto certified_redundant = [&](int i) {
    for (auto it = certs.rbegin(); it != certs.rend(); ++it) {
      const Eigen::RowVectorXd r = A.row(i) - it->ya;
      if (it->yb + r.dot(mid) + r.cwiseAbs().dot(half.transpose()) <= b(i) - tol) return true;
    }
    return false;
  };
  // Consecutive LPs over the same kept rows start from the previous optimal vertex.
  std::vector<int> warm_rows, warm_active;
  Eigen::VectorXd warm_x;
  auto classify = [&](int i, bool ray_shoot) {
    for (int guard = 0; guard < m + 1; ++guard) {
      const std::vector<int> rows = lp_rows_for(i);
      const int r = static_cast<int>(rows.size());
      Eigen::MatrixXd Al(r + 1, d);
      Eigen::VectorXd bl(r + 1);
      for (int a = 0; a < r; ++a) {
        Al.row(a) = A.row(rows[a]);
        bl(a) = b(rows[a]);
      }
      Al.row(r) = A.row(i);
      bl(r) = b(i) + 1.0;
      LpOptions lo;
      lo.stop_value = -(b(i) + 2.0 * tol);  // the row is violated inside P_R: no need to go on
      Eigen::VectorXd start = x0;
      if (rows == warm_rows && A.row(i).dot(warm_x) <= b(i) + 1.0) {
        start = warm_x;
        lo.warm = warm_active;
      }
      const LpResult lp = solve_lp(-A.row(i).transpose(), Al, bl, start, lo);
      ++out.lps;
      if (lp.status == LpStatus::Optimal &&
          std::find(lp.active.begin(), lp.active.end(), r) == lp.active.end()) {
        warm_rows = rows;
        warm_active = lp.active;
        warm_x = lp.x;
      }
      const double opt = A.row(i).dot(lp.x);
      if (lp.status == LpStatus::Stopped) {
        // fall through to the ray shooting below with the violating point
      } else if (lp.status == LpStatus::Optimal && opt <= b(i) - tol) {
        st[i] = kRedundant;
        remember_certificate(lp, rows, i);
        return;
      }
      if (lp.status == LpStatus::Optimal && opt <= b(i) + tol) {
        // Within tol of touching: either exactly redundant or a sliver facet thinner than the
        // partition's resolution; both are dropped (the region grows by less than tol).
        st[i] = kRedundant;
        return;
      }
      if (lp.status != LpStatus::Optimal && lp.status != LpStatus::Stopped) {
        // The double LP did not converge: decide exactly against every row not known redundant.
        std::vector<int> all;
        for (int j = 0; j < m; ++j)
          if (j != i && st[j] != kRedundant) all.push_back(j);
        ++out.exact_lps;
        const ExactLpAnswer ans = exact_max_compare(A, b, all, A.row(i).transpose(), b(i) + tol);
        if (ans == ExactLpAnswer::AtMost) {
          st[i] = kRedundant;
        } else {
          st[i] = kKept;
          wit[i] = lp.x - (opt - b(i)) * A.row(i).transpose();
          tied[i] = 1;
        }
        return;
      }
      if (!ray_shoot) {
        st[i] = kKept;
        wit[i] = lp.x - (opt - b(i)) * A.row(i).transpose();
        tied[i] = 1;
        return;
      }
      const Eigen::VectorXd u = lp.x - x0;
      const Shot s = shoot(A, slack0, st, u);
      if (s.row < 0 || st[s.row] == kKept) {  // numerically inconsistent: keep i conservatively
        st[i] = kKept;
        wit[i] = lp.x - (opt - b(i)) * A.row(i).transpose();
        tied[i] = 1;
        return;
      }
      keep(s, u);
      if (s.row == i) return;
    }
    st[i] = kKept;
    tied[i] = 1;
  };
  for (int i = 0; i < m; ++i)
    if (!is_box[i] && st[i] == kUnknown) {
      if (static_cast<int>(kept_rows.size()) != kept_count()) refresh_kept();
      if (dominated(i) || certified_redundant(i)) {
        st[i] = kRedundant;
        continue;
      }
      classify(i, true);
    }
  for (int i = 0; i < m; ++i)
    if (is_box[i] && st[i] == kUnknown) classify(i, true);
  // Rows kept from a tied shot may duplicate another kept row: test them against the rest.
  for (int i = 0; i < m; ++i)
    if (st[i] == kKept && tied[i]) {
      st[i] = kUnknown;
      classify(i, false);
    }
  for (int i = 0; i < m; ++i)
    if (st[i] == kKept) {
      out.rows.push_back(i);
      out.witness.push_back(wit[i]);
    }
  return out;
}

Ball facet_ball(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<int>& rows,
                int f, const Eigen::VectorXd& on_facet) {
  const int d = static_cast<int>(A.cols());
  Ball ball;
  if (d == 1) {
    ball.center = on_facet;
    ball.radius = 1.0;
    return ball;
  }
  const Eigen::VectorXd a = A.row(f).transpose();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::MatrixXd Q = qr.householderQ();
  const Eigen::MatrixXd N = Q.rightCols(d - 1);
  // Project the facet point exactly onto the hyperplane.
  const Eigen::VectorXd x0 = on_facet - (a.dot(on_facet) - b(f)) * a;
  std::vector<Eigen::RowVectorXd> Ar;
  std::vector<double> br;
  for (int j : rows) {
    if (j == f) continue;
    const Eigen::RowVectorXd an = A.row(j) * N;
    const double nrm = an.norm();
    const double rhs = b(j) - A.row(j).dot(x0);
    if (nrm < tol::kParallelToFacet)
      continue;  // parallel to the facet: constant on it (holds at on_facet)
    Ar.push_back(an / nrm);
    br.push_back(rhs / nrm);
  }
  Eigen::MatrixXd M(static_cast<Eigen::Index>(Ar.size()), d - 1);
  Eigen::VectorXd v(static_cast<Eigen::Index>(Ar.size()));
  for (std::size_t r = 0; r < Ar.size(); ++r) {
    M.row(static_cast<Eigen::Index>(r)) = Ar[r];
    v(static_cast<Eigen::Index>(r)) = br[r];
  }
  const Ball w = chebyshev_ball(M, v, Eigen::VectorXd::Zero(d - 1), 10.0);
  ball.center = x0 + N * w.center;
  ball.radius = w.radius;
  return ball;
}

}  // namespace empc::mpqp
