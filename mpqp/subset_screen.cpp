#include "mpqp/subset_screen.hpp"

#include <algorithm>
#include <cmath>

#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

SubsetScreen::SubsetScreen(const Eigen::MatrixXd& U, const Eigen::VectorXd& r, double tol)
    : U_(U), tol_(tol) {
  const Eigen::Index n = U.rows();
  Q_.resize(n, n);
  R_.setZero(n, n);
  res_.resize(n, n + 1);
  res_.col(0) = r;
  y_.resize(n);
  gap_.resize(n);
  ids_.reserve(static_cast<std::size_t>(n));
}

void SubsetScreen::push(int id) {
  const int j = depth_;
  const Eigen::Index n = Q_.rows();
  double* q = Q_.col(j).data();  // columns are contiguous: plain loops, no expression overhead
  const double* u = U_.col(id).data();
  std::copy(u, u + n, q);
  R_.col(j).setZero();
  // Modified Gram-Schmidt, twice: one pass loses orthogonality in proportion to the columns'
  // dependence; the second restores it to rounding (Giraud, Langou and Rozloznik, "twice is
  // enough").
  for (int pass = 0; pass < 2; ++pass)
    for (int i = 0; i < j; ++i) {
      const double* qi = Q_.col(i).data();
      double c = 0.0;
      for (Eigen::Index l = 0; l < n; ++l) c += qi[l] * q[l];
      for (Eigen::Index l = 0; l < n; ++l) q[l] -= c * qi[l];
      R_(i, j) += c;
    }
  double g2 = 0.0;
  for (Eigen::Index l = 0; l < n; ++l) g2 += q[l] * q[l];
  const double g = std::sqrt(g2);
  gap_(j) = g;
  R_(j, j) = g;
  if (!(g > tol::kScreenGap)) {
    bad_ = j;
  } else {
    const double* rj = res_.col(j).data();
    double* rn = res_.col(j + 1).data();
    double y = 0.0;
    for (Eigen::Index l = 0; l < n; ++l) {
      q[l] /= g;
      y += q[l] * rj[l];
    }
    for (Eigen::Index l = 0; l < n; ++l) rn[l] = rj[l] - y * q[l];
    y_(j) = y;
  }
  ids_.resize(static_cast<std::size_t>(j));
  ids_.push_back(id);
  ++depth_;
}

SubsetScreen::Verdict SubsetScreen::test(const std::vector<int>& cols) {
  const int k = static_cast<int>(cols.size());
  if (k > Q_.cols()) return Verdict::Unsure;
  int p = 0;
  while (p < depth_ && p < k && ids_[p] == cols[p]) ++p;
  depth_ = p;
  if (bad_ >= depth_) bad_ = -1;
  while (bad_ < 0 && depth_ < k) push(cols[depth_]);
  if (bad_ >= 0) return Verdict::Unsure;
  // Residual: the distance of r from the span, accurate to rounding for well separated columns.
  const double dist = res_.col(k).norm();
  if (dist > tol::kScreenMargin * tol_) return Verdict::Reject;
  if (dist > tol_ / tol::kScreenMargin) return Verdict::Unsure;
  // Multipliers: R lam = y. Their error grows with the conditioning of the columns, bounded
  // through the smallest gap (2^k / min gap over-estimates the condition number of unit columns
  // whose every column is that far from the span of the earlier ones).
  const Eigen::VectorXd lam =
      R_.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(y_.head(k));
  const double cond = std::ldexp(1.0, k) / gap_.head(k).minCoeff();
  const double err = tol::kRoundoff * cond * (1.0 + lam.cwiseAbs().maxCoeff());
  if (!lam.allFinite() || err > tol_ / (2.0 * tol::kScreenMargin)) return Verdict::Unsure;
  const double low = lam.minCoeff();
  if (low < -tol::kScreenMargin * tol_) return Verdict::Reject;
  if (low < -tol_ / tol::kScreenMargin) return Verdict::Unsure;
  return Verdict::Pass;
}

}  // namespace empc::mpqp
