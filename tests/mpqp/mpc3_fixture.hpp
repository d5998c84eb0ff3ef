#pragma once
// The partition of a small 3-parameter MPC, solved once per test binary, and a scan for the
// region holding a point: shared by the check's index and overlap-proof tests.
#include <utility>

#include "mpqp/benchmarks.hpp"
#include "mpqp/solver.hpp"

namespace empc::mpqp::test {

// The partition of a 3-parameter MPC, solved once for the tests below.
inline const std::pair<Problem, Partition>& mpc3() {
  static const std::pair<Problem, Partition> solved = [] {
    Problem P = random_stable_mpc(3, 1, 4, 11);
    Partition part = solve_mpqp(P);
    return std::make_pair(std::move(P), std::move(part));
  }();
  return solved;
}

// Index of the region holding theta (-1: none), by a scan.
inline int region_at(const Partition& part, const Eigen::VectorXd& th) {
  for (std::size_t r = 0; r < part.regions.size(); ++r)
    if ((part.regions[r].Ath * th - part.regions[r].bth).maxCoeff() <= 0)
      return static_cast<int>(r);
  return -1;
}

}  // namespace empc::mpqp::test
