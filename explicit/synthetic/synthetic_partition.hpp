#pragma once
// Synthetic partitions with known laws for the tests and benchmarks of reduction and trees, each
// cell a region with an
// irredundant H-representation (box faces included where they are facets), a Chebyshev ball,
// and a law drawn from a pool so that several cells share one first-move law. Rows of z beyond
// the first nu are drawn per cell, so they differ even where the first move is shared (as the
// later moves of an mpQP do). Two kinds of cells:
// - arrangement: the cells of an arrangement of random hyperplanes (every plane is global, so a
//   tree needs at most `planes` tests);
// - local cuts: the box split `planes` times, each time the cell with the largest Chebyshev ball
//   by a random plane through (near) its centre; a plane bounds only the pieces of the cell it
//   cut, so facets are local and nearly all distinct, as in an mpQP partition.
#include <cstdint>

#include "mpqp/partition.hpp"

namespace empc::expl {

struct SyntheticSpec {
  int p = 2;                // parameters
  int planes = 6;           // hyperplanes of the arrangement, or number of cuts
  bool local_cuts = false;  // local cuts instead of an arrangement
  int law_pool = 4;         // distinct first-move laws
  int nu = 2;               // first-move outputs
  int nz = 4;               // outputs of z (>= nu)
  std::uint64_t seed = 1;
  unsigned threads = 0;
};

// Box [-1, 1] x [0, 2] x [-1, 1] x ... (the second axis is shifted, to test non-centred boxes).
mpqp::Partition arrangement_partition(const SyntheticSpec& spec);

// Index of the first region containing theta (all rows within tol), -1 if none: the scan the
// tests compare the tree against.
int find_region(const mpqp::Partition& partition, const Eigen::VectorXd& theta, double tol = 0);

}  // namespace empc::expl
