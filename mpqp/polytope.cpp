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

// One redundancy removal: each row unknown, kept (with a witness on its facet) or redundant.
// The steps of irredundant_rows, in order: the unit box, sure facets by rays, the bounding box
// of the facets found, dominance by one kept row, then Clarkson's LPs.
class RowClassifier {
 public:
  RowClassifier(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<char>& is_box,
                const Eigen::VectorXd& x0, double tol, Irredundant& out)
      : A_(A),
        b_(b),
        is_box_(is_box),
        x0_(x0),
        tol_(tol),
        m_(static_cast<int>(A.rows())),
        d_(static_cast<int>(A.cols())),
        out_(out),
        st_(static_cast<std::size_t>(m_), kUnknown),
        tied_(static_cast<std::size_t>(m_), 0),
        wit_(static_cast<std::size_t>(m_)),
        slack0_(b - A * x0) {}

  // Over the unit box, max a'x = |a|_1: rows that hold on the whole box are redundant.
  void box_filter() {
    for (int i = 0; i < m_; ++i)
      if (!is_box_[i] && A_.row(i).lpNorm<1>() <= b_(i) - tol_) st_[i] = kRedundant;
  }

  // Sure facets first: rays along the axes and a few random directions.
  void sure_facets(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> gauss;
    for (int q = 0; q < 2 * d_ + 2 * d_; ++q) {
      Eigen::VectorXd u = Eigen::VectorXd::Zero(d_);
      if (q < 2 * d_) {
        u(q / 2) = (q % 2) ? -1.0 : 1.0;
      } else {
        for (int j = 0; j < d_; ++j) u(j) = gauss(rng);
      }
      const Shot s = shoot(A_, slack0_, st_, u);
      if (!s.tie) keep(s, u);
    }
  }

  // Bounding box of the polytope of the rows kept so far (2d small LPs): rows that hold on all
  // of it are redundant, which settles most rows without an LP of their own.
  void bounding_box_filter() {
    std::vector<int> rows;
    for (int j = 0; j < m_; ++j)
      if (st_[j] == kKept || is_box_[j]) rows.push_back(j);
    Eigen::MatrixXd Al(static_cast<Eigen::Index>(rows.size()), d_);
    Eigen::VectorXd bl(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t a = 0; a < rows.size(); ++a) {
      Al.row(static_cast<Eigen::Index>(a)) = A_.row(rows[a]);
      bl(static_cast<Eigen::Index>(a)) = b_(rows[a]);
    }
    Eigen::VectorXd lo(d_), hi(d_);
    for (int q = 0; q < d_; ++q) {
      Eigen::VectorXd c = Eigen::VectorXd::Zero(d_);
      c(q) = -1.0;
      hi(q) = std::min(1.0, solve_lp(c, Al, bl, x0_).x(q) + tol_);
      c(q) = 1.0;
      lo(q) = std::max(-1.0, solve_lp(c, Al, bl, x0_).x(q) - tol_);
      out_.lps += 2;
    }
    mid_ = 0.5 * (lo + hi);
    half_ = 0.5 * (hi - lo);
    for (int i = 0; i < m_; ++i)
      if (!is_box_[i] && st_[i] == kUnknown &&
          A_.row(i).dot(mid_) + A_.row(i).cwiseAbs().dot(half_.transpose()) <= b_(i) - tol_)
        st_[i] = kRedundant;
  }

  // Dominance by one kept row (see dominated()).
  void dominance_filter() {
    refresh_kept();
    for (int i = 0; i < m_; ++i)
      if (!is_box_[i] && st_[i] == kUnknown && dominated(i)) st_[i] = kRedundant;
  }

  // Clarkson: every row still unknown is tested by an LP against the rows kept so far; then the
  // rows kept from a tied shot, which may duplicate another kept row, against the rest.
  void clarkson() {
    for (int i = 0; i < m_; ++i)
      if (!is_box_[i] && st_[i] == kUnknown) {
        if (static_cast<int>(kept_rows_.size()) != kept_count()) refresh_kept();
        if (dominated(i) || certified_redundant(i)) {
          st_[i] = kRedundant;
          continue;
        }
        classify(i, true);
      }
    for (int i = 0; i < m_; ++i)
      if (is_box_[i] && st_[i] == kUnknown) classify(i, true);
    for (int i = 0; i < m_; ++i)
      if (st_[i] == kKept && tied_[i]) {
        st_[i] = kUnknown;
        classify(i, false);
      }
  }

  void collect() {
    for (int i = 0; i < m_; ++i)
      if (st_[i] == kKept) {
        out_.rows.push_back(i);
        out_.witness.push_back(wit_[i]);
      }
  }

 private:
  // Dual certificate of an LP that proved a row redundant: a_i = sum_j y_j a_j with y >= 0 over
  // the optimal vertex's rows (see certified_redundant()).
  struct Certificate {
    std::vector<int> rows;
    Eigen::VectorXd y;
    double yb = 0.0;
    Eigen::RowVectorXd ya;
  };

  void keep(const Shot& s, const Eigen::VectorXd& u) {
    if (s.row < 0) return;
    if (st_[s.row] != kKept) {
      st_[s.row] = kKept;
      wit_[s.row] = x0_ + s.t * u;
      tied_[s.row] = s.tie;
    } else if (tied_[s.row] && !s.tie) {
      wit_[s.row] = x0_ + s.t * u;
      tied_[s.row] = 0;
    }
  }

  // Row i kept, with the LP optimum projected onto its hyperplane as witness; tied, so the last
  // pass tests it again.
  void keep_at(int i, const LpResult& lp, double opt) {
    st_[i] = kKept;
    wit_[i] = lp.x - (opt - b_(i)) * A_.row(i).transpose();
    tied_[i] = 1;
  }

  // Dominance by one kept row j over the bounding box: a_i x = a_j x + (a_i - a_j) x <= b_j +
  // max_box (a_i - a_j) x. The rows of an MPC's constraints at successive steps are nearly
  // parallel, which the bounding box alone does not settle; this does, without an LP.
  bool dominated(int i) const {
    for (int j : kept_rows_) {
      const Eigen::RowVectorXd dlt = A_.row(i) - A_.row(j);
      if (b_(j) + dlt.dot(mid_) + dlt.cwiseAbs().dot(half_.transpose()) <= b_(i) - tol_)
        return true;
    }
    return false;
  }
  void refresh_kept() {
    kept_rows_.clear();
    for (int j = 0; j < m_; ++j)
      if (st_[j] == kKept && !is_box_[j]) kept_rows_.push_back(j);
  }
  int kept_count() const {
    int c = 0;
    for (int j = 0; j < m_; ++j) c += (st_[j] == kKept && !is_box_[j]);
    return c;
  }

  // The rows row i is tested against: those kept so far, and the box, which bounds the LP.
  std::vector<int> lp_rows_for(int i) const {
    std::vector<int> rows;
    for (int j = 0; j < m_; ++j)
      if (j != i && (st_[j] == kKept || (is_box_[j] && st_[j] != kRedundant))) rows.push_back(j);
    return rows;
  }

  // A row a_k close to a certified row a_i is redundant when sum_j y_j b_j + max over the
  // bounding box of (a_k - sum_j y_j a_j) x <= b_k: the rows of an MPC's constraints at
  // successive steps differ little, so one LP settles a whole run of them.
  void remember_certificate(const LpResult& lp, const std::vector<int>& rows, int i) {
    if (static_cast<int>(lp.active.size()) != d_) return;
    Eigen::MatrixXd AW(d_, d_);
    Certificate c;
    for (int a = 0; a < d_; ++a) {
      const int local = lp.active[a];
      if (local >= static_cast<int>(rows.size())) return;  // the tested row itself
      c.rows.push_back(rows[local]);
      AW.row(a) = A_.row(rows[local]);
    }
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(AW.transpose());
    c.y = lu.solve(A_.row(i).transpose());
    if (!c.y.allFinite() || (c.y.array() < 0).any()) return;
    c.ya = Eigen::RowVectorXd::Zero(d_);
    for (int a = 0; a < d_; ++a) {
      c.yb += c.y(a) * b_(c.rows[a]);
      c.ya += c.y(a) * A_.row(c.rows[a]);
    }
    if (certs_.size() >= 8) certs_.erase(certs_.begin());
    certs_.push_back(std::move(c));
  }
  bool certified_redundant(int i) const {
    for (auto it = certs_.rbegin(); it != certs_.rend(); ++it) {
      const Eigen::RowVectorXd r = A_.row(i) - it->ya;
      if (it->yb + r.dot(mid_) + r.cwiseAbs().dot(half_.transpose()) <= b_(i) - tol_) return true;
    }
    return false;
  }

  // max a_i x over the rows `rows` (and a_i x <= b_i + 1, which bounds it), stopped as soon as
  // the row is violated; consecutive LPs over the same rows start from the previous vertex.
  LpResult row_lp(int i, const std::vector<int>& rows) {
    const int r = static_cast<int>(rows.size());
    Eigen::MatrixXd Al(r + 1, d_);
    Eigen::VectorXd bl(r + 1);
    for (int a = 0; a < r; ++a) {
      Al.row(a) = A_.row(rows[a]);
      bl(a) = b_(rows[a]);
    }
    Al.row(r) = A_.row(i);
    bl(r) = b_(i) + 1.0;
    LpOptions lo;
    lo.stop_value = -(b_(i) + 2.0 * tol_);  // the row is violated inside P_R: no need to go on
    Eigen::VectorXd start = x0_;
    if (rows == warm_rows_ && A_.row(i).dot(warm_x_) <= b_(i) + 1.0) {
      start = warm_x_;
      lo.warm = warm_active_;
    }
    LpResult lp = solve_lp(-A_.row(i).transpose(), Al, bl, start, lo);
    ++out_.lps;
    if (lp.status == LpStatus::Optimal &&
        std::find(lp.active.begin(), lp.active.end(), r) == lp.active.end()) {
      warm_rows_ = rows;
      warm_active_ = lp.active;
      warm_x_ = lp.x;
    }
    return lp;
  }

  // The double LP did not converge: decide exactly against every row not known redundant.
  void classify_exactly(int i, const LpResult& lp, double opt) {
    std::vector<int> all;
    for (int j = 0; j < m_; ++j)
      if (j != i && st_[j] != kRedundant) all.push_back(j);
    ++out_.exact_lps;
    const ExactLpAnswer ans = exact_max_compare(A_, b_, all, A_.row(i).transpose(), b_(i) + tol_);
    if (ans == ExactLpAnswer::AtMost) {
      st_[i] = kRedundant;
    } else {
      keep_at(i, lp, opt);
    }
  }

  // Row i by LPs against the rows kept so far; when it is not redundant, the ray towards the LP
  // optimum finds a facet (kept), and the LP is repeated until row i itself is hit.
  void classify(int i, bool ray_shoot) {
    for (int guard = 0; guard < m_ + 1; ++guard) {
      const std::vector<int> rows = lp_rows_for(i);
      const LpResult lp = row_lp(i, rows);
      const double opt = A_.row(i).dot(lp.x);
      if (lp.status == LpStatus::Stopped) {
        // fall through to the ray shooting below with the violating point
      } else if (lp.status == LpStatus::Optimal && opt <= b_(i) - tol_) {
        st_[i] = kRedundant;
        remember_certificate(lp, rows, i);
        return;
      }
      if (lp.status == LpStatus::Optimal && opt <= b_(i) + tol_) {
        // Within tol of touching: either exactly redundant or a sliver facet thinner than the
        // partition's resolution; both are dropped (the region grows by less than tol).
        st_[i] = kRedundant;
        return;
      }
      if (lp.status != LpStatus::Optimal && lp.status != LpStatus::Stopped) {
        classify_exactly(i, lp, opt);
        return;
      }
      if (!ray_shoot) {
        keep_at(i, lp, opt);
        return;
      }
      const Eigen::VectorXd u = lp.x - x0_;
      const Shot s = shoot(A_, slack0_, st_, u);
      if (s.row < 0 || st_[s.row] == kKept) {  // numerically inconsistent: keep i conservatively
        keep_at(i, lp, opt);
        return;
      }
      keep(s, u);
      if (s.row == i) return;
    }
    st_[i] = kKept;
    tied_[i] = 1;
  }

  const Eigen::MatrixXd& A_;
  const Eigen::VectorXd& b_;
  const std::vector<char>& is_box_;
  const Eigen::VectorXd& x0_;
  const double tol_;
  const int m_, d_;
  Irredundant& out_;
  std::vector<char> st_, tied_;
  std::vector<Eigen::VectorXd> wit_;
  const Eigen::VectorXd slack0_;
  Eigen::VectorXd mid_, half_;  // the bounding box of the sure facets
  std::vector<int> kept_rows_;
  std::vector<Certificate> certs_;
  std::vector<int> warm_rows_, warm_active_;
  Eigen::VectorXd warm_x_;
};

}  // namespace

Irredundant irredundant_rows(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                             const std::vector<char>& is_box, const Eigen::VectorXd& x0,
                             std::uint64_t seed, double tol) {
  Irredundant out;
  RowClassifier rc(A, b, is_box, x0, tol, out);
  rc.box_filter();
  rc.sure_facets(seed);
  rc.bounding_box_filter();
  rc.dominance_filter();
  rc.clarkson();
  rc.collect();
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
  // The other rows restricted to the hyperplane, unit-norm, written in place (no row is
  // allocated on its own: this runs once per facet of every region).
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), d - 1);
  Eigen::VectorXd v(static_cast<Eigen::Index>(rows.size()));
  Eigen::RowVectorXd an(d - 1);
  Eigen::Index kept = 0;
  for (int j : rows) {
    if (j == f) continue;
    an.noalias() = A.row(j) * N;
    const double nrm = an.norm();
    const double rhs = b(j) - A.row(j).dot(x0);
    if (nrm < tol::kParallelToFacet)
      continue;  // parallel to the facet: constant on it (holds at on_facet)
    M.row(kept) = an / nrm;
    v(kept++) = rhs / nrm;
  }
  M.conservativeResize(kept, Eigen::NoChange);
  v.conservativeResize(kept);
  const Ball w = chebyshev_ball(M, v, Eigen::VectorXd::Zero(d - 1), 10.0);
  ball.center = x0 + N * w.center;
  ball.radius = w.radius;
  return ball;
}

}  // namespace empc::mpqp
