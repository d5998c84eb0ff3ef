#pragma once
// A spatial index over axis-aligned boxes (Boost.Geometry's R-tree, bulk-loaded): which boxes meet
// a query box. The partition check asks it for the regions that can hold a point instead of
// scanning all regions. The R-tree's dimension is a compile-time parameter: p <= 8 is padded to 2,
// 4 or 8 dimensions with [0, 0] extents (which every padded query meets); larger p falls back to a
// linear scan, with the same answers.
#include <Eigen/Dense>
#include <memory>
#include <vector>

namespace empc::mpqp {

class BoxIndex {
 public:
  // Box r is [lo[r], hi[r]] (closed); all of one dimension p >= 1.
  BoxIndex(const std::vector<Eigen::VectorXd>& lo, const std::vector<Eigen::VectorXd>& hi);
  ~BoxIndex();
  BoxIndex(const BoxIndex&) = delete;
  BoxIndex& operator=(const BoxIndex&) = delete;
  // Indices of the boxes meeting [qlo, qhi] (touching counts), ascending, in `out` (cleared).
  // Safe to call from several threads at once.
  void query(const Eigen::VectorXd& qlo, const Eigen::VectorXd& qhi, std::vector<int>& out) const;
  // Whether an R-tree answers (false: the linear fallback of large p).
  bool indexed() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace empc::mpqp
