#pragma once
// The regions of a partition in unit-box coordinates and the search for the region holding a
// point, for the partition check. A spatial index over boxes that hold each region grown by the
// containment tolerance narrows every search to the regions that can hold the point; the answer
// is the one a scan over all regions in index order gives (the first region that holds it).
#include <Eigen/Dense>
#include <memory>
#include <unordered_map>
#include <vector>

#include "mpqp/active_set.hpp"
#include "mpqp/box_index.hpp"
#include "mpqp/partition.hpp"
#include "mpqp/qp_dense.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

// Regions in unit-box coordinates s (theta = c + D s) with unit rows: tolerances mean the same in
// every direction there.
struct ScaledRegions {
  std::vector<Eigen::MatrixXd> A;
  std::vector<Eigen::VectorXd> b;
  Eigen::VectorXd c, D;
  Eigen::VectorXd to_s(const Eigen::VectorXd& th) const { return (th - c).cwiseQuotient(D); }
  Eigen::VectorXd to_theta(const Eigen::VectorXd& s) const { return c + D.cwiseProduct(s); }
};

ScaledRegions scale_regions(const Partition& part);

// Boxes of the regions in s, by two LPs per coordinate from the Chebyshev centre.
struct RegionBoxes {
  // The region's bounding box, clipped to [-1, 1]^p ([-1, 1] where an LP fails).
  std::vector<Eigen::VectorXd> lo, hi;
  // A box holding {A s <= b + Locator::kTol} (the region grown by the containment tolerance),
  // padded by Locator::kPad against the LPs' rounding; [-2, 2] where an LP fails.
  std::vector<Eigen::VectorXd> search_lo, search_hi;
};

RegionBoxes region_boxes(const Partition& part, const ScaledRegions& S, unsigned threads);

class Locator {
 public:
  // Without `boxes` (or with use_index false) every search scans all regions.
  Locator(const Partition& part, const ScaledRegions& S, const RegionBoxes* boxes, bool use_index);
  ~Locator();

  bool contains(int r, const Eigen::VectorXd& s, double tol) const {
    return S_.A[r].rows() == 0 || (S_.A[r] * s - S_.b[r]).maxCoeff() <= tol;
  }
  // Ascending indices of regions that may hold a point within `reach` (per coordinate) of s
  // within containment tolerance kTol: those whose search box meets [s - reach, s + reach].
  // All regions without the index or for s outside the index's domain (|s_q| > kDomain).
  void candidates(const Eigen::VectorXd& s, double reach, std::vector<int>& out) const;
  // The region containing s: first the ones named by the QP's active sets, then a search.
  int locate(const Eigen::VectorXd& s, const QpResult* qp, bool& by_scan) const {
    return locate_if(s, qp, by_scan, kTol, [](int) { return true; });
  }
  // The same among the regions `accept` takes, with containment tolerance `tol` <= kTol.
  template <class Accept>
  int locate_if(const Eigen::VectorXd& s, const QpResult* qp, bool& by_scan, double tol,
                const Accept& accept) const {
    by_scan = false;
    if (qp) {
      std::vector<std::vector<int>> hints{qp->active};
      std::vector<int> strong;
      const double eps = tol::kStrongMultiplier * (1.0 + qp->lambda.cwiseAbs().maxCoeff());
      for (int i : qp->active)
        if (qp->lambda(i) > eps) strong.push_back(i);
      hints.push_back(strong);
      for (const auto& h : hints) {
        const auto it = by_active_.find(h);
        if (it != by_active_.end() && accept(it->second) && contains(it->second, s, tol))
          return it->second;
      }
    }
    by_scan = true;
    std::vector<int> cand;
    candidates(s, 0.0, cand);
    for (int r : cand)
      if (accept(r) && contains(r, s, tol)) return r;
    return -1;
  }
  int regions() const { return static_cast<int>(S_.A.size()); }

  static constexpr double kTol = 1e-9;      // containment tolerance of the check's searches
  static constexpr double kPad = 1e-8;      // search boxes' margin over their LPs
  static constexpr double kDomain = 1.5;    // the index answers for |s_q| <= kDomain
  static constexpr double kFallback = 2.0;  // search box half-width where an LP fails

 private:
  const ScaledRegions& S_;
  std::unordered_map<std::vector<int>, int, ActiveSetHash> by_active_;
  std::unique_ptr<BoxIndex> index_;
};

}  // namespace empc::mpqp
