#include "mpqp/region_locator.hpp"

#include <algorithm>

#include "common/parallel.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

ScaledRegions scale_regions(const Partition& part) {
  ScaledRegions S;
  S.c = 0.5 * (part.theta_lb + part.theta_ub);
  S.D = (0.5 * (part.theta_ub - part.theta_lb)).cwiseMax(tol::kTinyScale);
  for (const Region& r : part.regions) {
    Eigen::MatrixXd A = r.Ath * S.D.asDiagonal();
    Eigen::VectorXd b = r.bth - r.Ath * S.c;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      const double nrm = A.row(i).norm();
      if (nrm > 0) {
        A.row(i) /= nrm;
        b(i) /= nrm;
      }
    }
    S.A.push_back(std::move(A));
    S.b.push_back(std::move(b));
  }
  return S;
}

RegionBoxes region_boxes(const Partition& part, const ScaledRegions& S, unsigned threads) {
  const std::size_t nr = part.regions.size();
  const Eigen::Index p = S.c.size();
  RegionBoxes B;
  B.lo.resize(nr);
  B.hi.resize(nr);
  B.search_lo.resize(nr);
  B.search_hi.resize(nr);
  parallel_for(
      nr,
      [&](std::size_t r) {
        B.lo[r] = -Eigen::VectorXd::Ones(p);
        B.hi[r] = Eigen::VectorXd::Ones(p);
        B.search_lo[r] = Eigen::VectorXd::Constant(p, -Locator::kFallback);
        B.search_hi[r] = Eigen::VectorXd::Constant(p, Locator::kFallback);
        const Eigen::VectorXd x0 = S.to_s(part.regions[r].center);
        const Eigen::VectorXd grown = S.b[r].array() + Locator::kTol;
        for (Eigen::Index q = 0; q < p; ++q) {
          Eigen::VectorXd c = Eigen::VectorXd::Zero(p);
          c(q) = -1.0;
          const LpResult a = solve_lp(c, S.A[r], S.b[r], x0);
          if (a.status == LpStatus::Optimal) B.hi[r](q) = std::min(1.0, a.x(q));
          const LpResult ga = solve_lp(c, S.A[r], grown, x0);
          if (ga.status == LpStatus::Optimal) B.search_hi[r](q) = ga.x(q) + Locator::kPad;
          c(q) = 1.0;
          const LpResult b = solve_lp(c, S.A[r], S.b[r], x0);
          if (b.status == LpStatus::Optimal) B.lo[r](q) = std::max(-1.0, b.x(q));
          const LpResult gb = solve_lp(c, S.A[r], grown, x0);
          if (gb.status == LpStatus::Optimal) B.search_lo[r](q) = gb.x(q) - Locator::kPad;
        }
        // The search box must hold the tight box widened by the check's tolerances even where
        // the LPs round differently.
        B.search_lo[r] = B.search_lo[r].cwiseMin((B.lo[r].array() - Locator::kPad).matrix());
        B.search_hi[r] = B.search_hi[r].cwiseMax((B.hi[r].array() + Locator::kPad).matrix());
      },
      threads);
  return B;
}

Locator::Locator(const Partition& part, const ScaledRegions& S, const RegionBoxes* boxes,
                 bool use_index)
    : S_(S) {
  for (std::size_t r = 0; r < part.regions.size(); ++r)
    by_active_.emplace(part.regions[r].active, static_cast<int>(r));
  if (boxes && use_index && !part.regions.empty())
    index_ = std::make_unique<BoxIndex>(boxes->search_lo, boxes->search_hi);
}

Locator::~Locator() = default;

void Locator::candidates(const Eigen::VectorXd& s, double reach, std::vector<int>& out) const {
  if (!index_ || !(s.cwiseAbs().maxCoeff() <= kDomain)) {  // NaN: scan too
    out.resize(S_.A.size());
    for (std::size_t r = 0; r < out.size(); ++r) out[r] = static_cast<int>(r);
    return;
  }
  index_->query(s.array() - reach, s.array() + reach, out);
}

}  // namespace empc::mpqp
