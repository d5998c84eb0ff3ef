#pragma once
// A random but valid ControllerTable with the real dimensions (theta_fb in R^8, theta_ff in R^4)
// and plausible magnitudes: for the runtime's tests, its benchmark and the fuzzer's seed blobs,
// which need tables of a chosen size and depth before (or without) a compiled grid.
#include <cstdint>

#include "explicit/controller_table.hpp"

namespace empc::expl {

struct SyntheticTableSpec {
  int n_speed = 2, n_fuel = 3;
  int depth = 3;                   // every tree is full with this many levels of hyperplanes
  int laws = 4;                    // distinct laws per controller (leaves draw from them)
  double reuse_hyperplane = 0.25;  // chance that a node repeats a hyperplane of its tree
  bool two_variants = false;  // every node gets a second FB and FF variant, split at x_egr 0.15
  bool one_law = false;       // all leaves of a controller share one law (branching is moot)
  // > 0: every other leaf is a lattice leaf of this many of its controller's laws (at most
  // `laws` and kMaxLatticeLaws) with 1 to `lattice_terms` random masks per output.
  int lattice_laws = 0;
  int lattice_terms = 3;
  std::uint64_t seed = 1;
};

// The trees are stored depth-first (not in the blob's breadth-first order) so that writing a
// blob exercises the reordering. Node (n_speed-1, n_fuel-1) is marked infeasible.
ControllerTable synthetic_table(const SyntheticTableSpec& spec);

}  // namespace empc::expl
