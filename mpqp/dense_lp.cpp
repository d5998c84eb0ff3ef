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
    int r = -1;
    double ratio = 0;
    for (int i = 0; i < m_; ++i) {
      const double d = D_[static_cast<std::size_t>(i) * c + q];
      if (d <= tol::kDenseLpPivot) continue;
      const double t = std::max(rhs_[i], 0.0) / d;
      if (r < 0 || t < ratio - tol::kDenseLpRatioTie ||
          (t <= ratio + tol::kDenseLpRatioTie && basic_[i] < basic_[r])) {
        r = i;
        ratio = t;
      }
    }
    if (r < 0) return false;  // unbounded: impossible with finite bounds, so numerical trouble
    degenerate_run = ratio <= tol::kDenseLpDegenerateStep ? degenerate_run + 1 : 0;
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
  if (!iterate()) return result;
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

bool DenseLp::read_point() {
  x_.assign(lb_.begin(), lb_.end());
  for (int i = 0; i < m_; ++i)
    if (basic_[i] < n_) x_[basic_[i]] += std::max(rhs_[i], 0.0);
  // The dictionary is updated in place, pivot after pivot, without refactorization; on
  // degenerate cells (a region touching several path planes) rounding can leave it claiming an
  // optimum at a point that violates the rows. Such an answer would put a region on the wrong
  // side of a plane, so it is checked against the rows as given and reported as a failure.
  for (int i = 0; i < m_; ++i) {
    double v = -rhs0_[static_cast<std::size_t>(i)];
    for (int j = 0; j < n_; ++j)
      v += rows_[static_cast<std::size_t>(i) * n_ + j] * (x_[j] - lb_[j]);
    if (!(v <= tol::kDenseLpResultFeasibility)) return false;
  }
  for (int j = 0; j < n_; ++j)
    if (!(x_[j] >= lb_[j] - tol::kDenseLpResultFeasibility)) return false;
  return true;
}

}  // namespace empc::mpqp
