#pragma once
// The generated benchmark set of the offline solver (and test problems): MPCs condensed into
// mpQPs in the canonical form. Self-contained: the condensing here is small on purpose and is not
// the project's MPC formulation (explicit/), only problems of the same kind and size.
#include <cstdint>
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::mpqp {

// The classic double integrator: A = [[1,1],[0,1]], B = [[0.5],[1]], |u| <= 1, |x_j| <= 10
// (j = 1..N), Q = I, R = 1, terminal weight from the DARE; theta = x0 in [-10, 10]^2.
Problem double_integrator_mpc(int horizon);

// A random stable system (seeded): spectral radius 0.5..0.95, |u| <= 1, |x_j| <= 5, Q = I,
// R = 1 (scaled), DARE terminal weight; theta = x0 in [-4, 4]^nx.
Problem random_stable_mpc(int nx, int nu, int horizon, std::uint64_t seed);

// The 8-parameter rate-based 2x2 tracking MPC shaped like the FB MPC: theta = [dx(2), e(2),
// x_prev(2), u_prev(2)], decision the input moves of `blocks` move blocks over a 50-step horizon
// plus one slack softening the state limits; input limits 0..100 % hard; state limits soft at the
// FB design's steps 1, 2, 5, 10, 25, 50 (those up to the horizon, and always the last); DARE
// terminal weight on (dx_N, e_N). Units: bar and fraction per percent.
Problem rate_tracking_mpc(int blocks, int horizon = 50);

struct BenchmarkCase {
  std::string group;  // "double integrator", "random", "rate-based"
  Problem problem;
};
// quick: a shorter list (the small members of each group).
std::vector<BenchmarkCase> benchmark_set(bool quick);

}  // namespace empc::mpqp
