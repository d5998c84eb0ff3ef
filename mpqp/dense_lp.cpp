#include "mpqp/dense_lp.hpp"

#include <algorithm>
#include <cmath>

#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

void DenseLp::reset(int n, const double* lb, const double* ub) {
  n_ = n;
  m_ = 0;
  lb_.assign(lb, lb + n);
  ub_.assign(ub, ub + n);
  rows_.clear();
  rhs0_.clear();
  // The upper bounds y_j <= ub_j - lb_j are ordinary rows; the lower bounds are y >= 0.
  std::vector<double> e(n, 0.0);
  for (int j = 0; j < n; ++j) {
    e[j] = 1.0;
    add_row(e.data(), ub[j]);
    e[j] = 0.0;
  }
}

void DenseLp::add_row(const double* a, double b) {
  // a'x <= b with x = y + lb  <=>  a'y <= b - a'lb.
  double shift = 0;
  for (int j = 0; j < n_; ++j) {
    rows_.push_back(a[j]);
    shift += a[j] * lb_[j];
  }
  rhs0_.push_back(b - shift);
  ++m_;
}

void DenseLp::pivot(int r, int q) {
  const int c = cols_;
  double* row_r = &D_[static_cast<std::size_t>(r) * c];
  const double inv = 1.0 / row_r[q];
  for (int k = 0; k < c; ++k) row_r[k] *= inv;
  row_r[q] = inv;
  rhs_[r] *= inv;
  for (int i = 0; i < m_; ++i) {
    if (i == r) continue;
    double* row_i = &D_[static_cast<std::size_t>(i) * c];
    const double f = row_i[q];
    if (f == 0.0) continue;
    for (int k = 0; k < c; ++k) row_i[k] -= f * row_r[k];
    row_i[q] = -f * inv;
    rhs_[i] -= f * rhs_[r];
  }
  const double f = obj_[q];
  if (f != 0.0) {
    for (int k = 0; k < c; ++k) obj_[k] -= f * row_r[k];
    obj_[q] = -f * inv;
    z0_ += f * rhs_[r];
  }
  std::swap(basic_[r], nonbasic_[q]);
}

int DenseLp::leaving_row(int q, bool bland) const {
  // Two passes: the shortest step, then among the rows within kDenseLpRatioTie of it the largest
  // pivot (Bland's rule: the lowest basic index, which cannot cycle). At a degenerate vertex many
  // rows tie at a zero step; taking the first by index could pivot on an entry of 1e-9 (a cell
  // of the whole-grid compile did), which multiplies the dictionary's rounding by 1e9 and left
  // it claiming an optimum 0.011 below the maximum.
  const int c = cols_;
  double ratio = -1;
  for (int i = 0; i < m_; ++i) {
    const double d = D_[static_cast<std::size_t>(i) * c + q];
    if (d <= tol::kDenseLpPivot) continue;
    const double t = std::max(rhs_[i], 0.0) / d;
    if (ratio < 0 || t < ratio) ratio = t;
  }
  if (ratio < 0) return -1;
  int r = -1;
  double best = 0;
  for (int i = 0; i < m_; ++i) {
    const double d = D_[static_cast<std::size_t>(i) * c + q];
    if (d <= tol::kDenseLpPivot || std::max(rhs_[i], 0.0) / d > ratio + tol::kDenseLpRatioTie)
      continue;
    if (r < 0 || (bland ? basic_[i] < basic_[r] : d > best)) {
      r = i;
      best = d;
    }
  }
  return r;
}

bool DenseLp::iterate() {
  const int c = cols_;
  int degenerate_run = 0;
  const int max_iterations = 50 * (m_ + c) + 100;
  for (int it = 0; it < max_iterations; ++it) {
    const bool bland = degenerate_run >= tol::kDenseLpDegenerateRunForBland;
    int q = -1;
    double best = tol::kDenseLpOptimality;
    for (int k = 0; k < c; ++k) {
      if (obj_[k] > tol::kDenseLpOptimality) {
        if (bland) {
          if (q < 0 || nonbasic_[k] < nonbasic_[q]) q = k;
        } else if (obj_[k] > best) {
          best = obj_[k];
          q = k;
        }
      }
    }
    if (q < 0) return true;
    const int r = leaving_row(q, bland);
    if (r < 0) return false;  // unbounded: impossible with finite bounds, so numerical trouble
    const double d = D_[static_cast<std::size_t>(r) * c + q];
    degenerate_run =
        std::max(rhs_[r], 0.0) / d <= tol::kDenseLpDegenerateStep ? degenerate_run + 1 : 0;
    pivot(r, q);
  }
  return false;
}

DenseLpResult DenseLp::maximize(const double* c) {
  DenseLpResult result;
  load_dictionary();
  const Phase1 p1 = phase_one();
  if (p1 != Phase1::feasible) {
    if (p1 == Phase1::infeasible) result.status = DenseLpStatus::infeasible;
    return result;
  }
  drop_artificial();
  set_objective(c);
  // The dictionary is updated in place, pivot after pivot; its reduced costs can drift from the
  // rows' (a near-singular pivot on a degenerate cell). An optimum counts only once the basis,
  // factored afresh from the rows as given, confirms it; otherwise the dictionary is rebuilt from
  // that factorization and the simplex goes on from there.
  for (int round = 0;; ++round) {
    if (!iterate()) return result;
    if (!factor_basis()) return result;
    if (confirmed_optimal(c)) break;
    if (round == tol::kDenseLpRefreshes) return result;
    refresh(c);
  }
  if (!read_point()) return result;
  result.status = DenseLpStatus::optimal;
  result.value = 0;
  for (int j = 0; j < n_; ++j) result.value += c[j] * x_[j];
  return result;
}

void DenseLp::load_dictionary() {
  // The slack of every row basic, y nonbasic at 0; one extra column for phase 1's artificial x0
  // (variable index n + m).
  cols_ = n_ + 1;
  D_.assign(static_cast<std::size_t>(m_) * cols_, 0.0);
  for (int i = 0; i < m_; ++i)
    for (int j = 0; j < n_; ++j)
      D_[static_cast<std::size_t>(i) * cols_ + j] = rows_[static_cast<std::size_t>(i) * n_ + j];
  rhs_ = rhs0_;
  basic_.resize(m_);
  nonbasic_.resize(cols_);
  for (int i = 0; i < m_; ++i) basic_[i] = n_ + i;
  for (int j = 0; j < n_; ++j) nonbasic_[j] = j;
  nonbasic_[n_] = n_ + m_;
  obj_.assign(cols_, 0.0);
  z0_ = 0;
}

DenseLp::Phase1 DenseLp::phase_one() {
  // Needed only when y = 0 violates a row: maximize -x0 over the rows a'y - x0 <= rhs, entering
  // x0 at the most violated row, which makes the dictionary feasible.
  const int artificial = n_ + m_;
  int worst = 0;
  for (int i = 1; i < m_; ++i)
    if (rhs_[i] < rhs_[worst]) worst = i;
  if (!(m_ > 0 && rhs_[worst] < 0)) return Phase1::feasible;
  for (int i = 0; i < m_; ++i) D_[static_cast<std::size_t>(i) * cols_ + n_] = -1.0;
  obj_[n_] = -1.0;
  pivot(worst, n_);
  if (!iterate()) return Phase1::failed;
  if (z0_ < -tol::kDenseLpFeasibility) return Phase1::infeasible;
  // Drive x0 out of the basis if it stayed there (at zero).
  for (int i = 0; i < m_; ++i) {
    if (basic_[i] != artificial) continue;
    int q = -1;
    for (int k = 0; k < cols_; ++k) {
      const double d = std::abs(D_[static_cast<std::size_t>(i) * cols_ + k]);
      if (nonbasic_[k] != artificial && d > tol::kDenseLpPivot &&
          (q < 0 || d > std::abs(D_[i * cols_ + q])))
        q = k;
    }
    if (q < 0) return Phase1::failed;
    pivot(i, q);
  }
  return Phase1::feasible;
}

void DenseLp::drop_artificial() {
  // Remove the artificial column (nonbasic now) by moving the last column into its place, then
  // compact the dictionary to n columns.
  const int artificial = n_ + m_;
  int qa = static_cast<int>(std::find(nonbasic_.begin(), nonbasic_.end(), artificial) -
                            nonbasic_.begin());
  const int last = cols_ - 1;
  if (qa != last) {
    for (int i = 0; i < m_; ++i)
      D_[static_cast<std::size_t>(i) * cols_ + qa] = D_[static_cast<std::size_t>(i) * cols_ + last];
    nonbasic_[qa] = nonbasic_[last];
  }
  for (int i = 0; i < m_; ++i)
    for (int k = 0; k < n_; ++k)
      D_[static_cast<std::size_t>(i) * n_ + k] = D_[static_cast<std::size_t>(i) * cols_ + k];
  cols_ = n_;
  nonbasic_.resize(n_);
}

void DenseLp::set_objective(const double* c) {
  // Phase 2 objective c'y (+ c'lb) in terms of the current nonbasic variables.
  obj_.assign(cols_, 0.0);
  z0_ = 0;
  for (int k = 0; k < cols_; ++k)
    if (nonbasic_[k] < n_) obj_[k] += c[nonbasic_[k]];
  for (int i = 0; i < m_; ++i) {
    const int v = basic_[i];
    if (v >= n_) continue;
    z0_ += c[v] * rhs_[i];
    for (int k = 0; k < cols_; ++k) obj_[k] -= c[v] * D_[static_cast<std::size_t>(i) * cols_ + k];
  }
}

bool DenseLp::factor_basis() {
  // The nonbasic variables fix y: y_j = x_k for a nonbasic y_j, a_r'y = rhs0_r - x_k for a
  // nonbasic slack of row r; so B y = beta + S x_N, B's row k being e_j or a_r and S = diag(+-1).
  // B is factored as P B = L U (partial pivoting), in place in B_.
  const int n = n_;
  B_.assign(static_cast<std::size_t>(n) * n, 0.0);
  beta_.assign(n, 0.0);
  sign_.assign(n, 1.0);
  perm_.resize(n);
  for (int k = 0; k < n; ++k) {
    const int v = nonbasic_[k];
    double* row = &B_[static_cast<std::size_t>(k) * n];
    perm_[k] = k;
    if (v < n) {
      row[v] = 1.0;
      continue;
    }
    const double* a = &rows_[static_cast<std::size_t>(v - n) * n];
    std::copy(a, a + n, row);
    beta_[k] = rhs0_[static_cast<std::size_t>(v - n)];
    sign_[k] = -1.0;
  }
  for (int j = 0; j < n; ++j) {
    int p = j;
    for (int i = j + 1; i < n; ++i)
      if (std::abs(B_[static_cast<std::size_t>(i) * n + j]) >
          std::abs(B_[static_cast<std::size_t>(p) * n + j]))
        p = i;
    if (!(std::abs(B_[static_cast<std::size_t>(p) * n + j]) > tol::kDenseLpSingularBasis))
      return false;
    if (p != j) {
      std::swap_ranges(&B_[static_cast<std::size_t>(p) * n],
                       &B_[static_cast<std::size_t>(p) * n] + n,
                       &B_[static_cast<std::size_t>(j) * n]);
      std::swap(perm_[p], perm_[j]);
    }
    const double inv = 1.0 / B_[static_cast<std::size_t>(j) * n + j];
    for (int i = j + 1; i < n; ++i) {
      double* row_i = &B_[static_cast<std::size_t>(i) * n];
      const double f = row_i[j] * inv;
      row_i[j] = f;
      if (f == 0.0) continue;
      for (int k = j + 1; k < n; ++k) row_i[k] -= f * B_[static_cast<std::size_t>(j) * n + k];
    }
  }
  return true;
}

void DenseLp::solve(double* x) {
  // B x = b (b in x): L U x = P b.
  const int n = n_;
  work_.assign(n, 0.0);
  for (int i = 0; i < n; ++i) work_[i] = x[perm_[i]];
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < i; ++k) work_[i] -= B_[static_cast<std::size_t>(i) * n + k] * work_[k];
  for (int i = n - 1; i >= 0; --i) {
    for (int k = i + 1; k < n; ++k) work_[i] -= B_[static_cast<std::size_t>(i) * n + k] * work_[k];
    work_[i] /= B_[static_cast<std::size_t>(i) * n + i];
  }
  std::copy(work_.begin(), work_.end(), x);
}

bool DenseLp::confirmed_optimal(const double* c) {
  // The reduced cost of nonbasic k is s_k w_k with B' w = c: B' = U' L' P, so U' z = c, then
  // L' u = z and w = P' u.
  const int n = n_;
  work_.assign(c, c + n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) work_[i] -= B_[static_cast<std::size_t>(k) * n + i] * work_[k];
    work_[i] /= B_[static_cast<std::size_t>(i) * n + i];
  }
  for (int i = n - 1; i >= 0; --i)
    for (int k = i + 1; k < n; ++k) work_[i] -= B_[static_cast<std::size_t>(k) * n + i] * work_[k];
  for (int i = 0; i < n; ++i)
    if (sign_[perm_[i]] * work_[i] > tol::kDenseLpConfirmedOptimality) return false;
  return true;
}

void DenseLp::refresh(const double* c) {
  // The dictionary of the current basis from the rows as given: y = B^-1 beta + B^-1 S x_N.
  const int n = n_;
  y0_ = beta_;
  solve(y0_.data());
  M_.assign(static_cast<std::size_t>(n) * n, 0.0);  // column k of B^-1 S, stored as row k
  for (int k = 0; k < n; ++k) {
    double* col = &M_[static_cast<std::size_t>(k) * n];
    col[k] = sign_[k];
    solve(col);
  }
  z0_ = 0;
  for (int j = 0; j < n; ++j) z0_ += c[j] * y0_[j];
  for (int k = 0; k < n; ++k) {
    const double* col = &M_[static_cast<std::size_t>(k) * n];
    obj_[k] = 0;
    for (int j = 0; j < n; ++j) obj_[k] += c[j] * col[j];
  }
  for (int i = 0; i < m_; ++i) {
    const int v = basic_[i];
    double* row = &D_[static_cast<std::size_t>(i) * n];
    if (v < n) {
      rhs_[i] = y0_[v];
      for (int k = 0; k < n; ++k) row[k] = -M_[static_cast<std::size_t>(k) * n + v];
      continue;
    }
    const double* a = &rows_[static_cast<std::size_t>(v - n) * n];
    rhs_[i] = rhs0_[static_cast<std::size_t>(v - n)];
    for (int j = 0; j < n; ++j) rhs_[i] -= a[j] * y0_[j];
    for (int k = 0; k < n; ++k) {
      const double* col = &M_[static_cast<std::size_t>(k) * n];
      row[k] = 0;
      for (int j = 0; j < n; ++j) row[k] += a[j] * col[j];
    }
  }
}

bool DenseLp::read_point() {
  // The point read off the dictionary (basic y_j = rhs, nonbasic ones 0), else the vertex of the
  // basis solved afresh from its rows (B y = beta): the dictionary's right-hand side carries the
  // rounding of every pivot (2.9e-8 on a sliver cell of the whole-grid compile), the solve the
  // conditioning of the basis (a near-duplicate row in it), and either can fail where the other
  // holds. A point is checked against the rows as given: a basis that rounding made infeasible
  // would put a region on the wrong side of a plane, and is reported as a failure.
  y0_.assign(n_, 0.0);
  for (int i = 0; i < m_; ++i)
    if (basic_[i] < n_) y0_[basic_[i]] = std::max(rhs_[i], 0.0);
  if (!feasible(y0_.data())) {
    y0_ = beta_;
    solve(y0_.data());
    if (!feasible(y0_.data())) return false;
  }
  x_.assign(lb_.begin(), lb_.end());
  for (int j = 0; j < n_; ++j) x_[j] += y0_[j];
  return true;
}

bool DenseLp::feasible(const double* y) const {
  for (int i = 0; i < m_; ++i) {
    double v = -rhs0_[static_cast<std::size_t>(i)];
    for (int j = 0; j < n_; ++j) v += rows_[static_cast<std::size_t>(i) * n_ + j] * y[j];
    if (!(v <= tol::kDenseLpResultFeasibility)) return false;
  }
  for (int j = 0; j < n_; ++j)
    if (!(y[j] >= -tol::kDenseLpResultFeasibility)) return false;
  return true;
}

}  // namespace empc::mpqp
