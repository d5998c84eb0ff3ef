#pragma once
// How close to touching a region's row may come and still be dropped as redundant.

#include <Eigen/Dense>
#include <algorithm>

namespace empc::mpqp {

// A row the LPs of irredundant_rows find within `tol` of touching the region is dropped, which
// grows the region by up to tol; outside its true region the law z = K s + k moves away from the
// true optimizer at the rate |K|, so tol shrinks with |K|: with a fixed 1e-9, slivers of the
// 3-block tracking MPC lost barely violated multiplier rows and their laws were wrong at the
// region's vertices (docs/mpqp_degeneracy.md; the test
// DependentRows.ThreeBlockSliverRegionsKeepBarelyViolatedRows).
inline double redundancy_tolerance(const Eigen::MatrixXd& K) {
  return std::clamp(1e-9 / (1.0 + K.norm()), 1e-13, 1e-9);
}

}  // namespace empc::mpqp
