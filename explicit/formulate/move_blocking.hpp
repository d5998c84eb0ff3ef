#pragma once
// Move blocking as linear maps from the decision moves to the input of each prediction step.
// Semantics (also in explicit/formulate/point_model.hpp): the input u is constant within a block
// and held at the last block's value after it. With w = [w_0; ...; w_(Nc-1)] (nu entries per
// block):
//  - Rate (FB MPC, the input is du): du_j = w_i at the first step of block i, du_j = 0 elsewhere;
//  - Absolute (FF MPC, the input is ut): ut_j = w_i on block i, ut_j = w_(Nc-1) after the last.
#include <Eigen/Dense>
#include <vector>

#include "explicit/formulate/point_model.hpp"

namespace empc::expl {

enum class MoveKind { Rate, Absolute };

// First step of each block: start_0 = 0, start_i = lengths_0 + ... + lengths_(i-1).
std::vector<int> block_starts(const std::vector<int>& lengths);

// T_j (nu x nu * Nc) with input_j = T_j w, for j = 0..N-1. Requires sum(lengths) <= N.
std::vector<Eigen::MatrixXd> blocking_maps(MoveKind kind, const std::vector<int>& lengths, int N,
                                           int nu);

// Nc blocks of lengths 1, 2, 4, ..., 2^(Nc-1) (the input is held after the last): fine moves
// where the first move is decided, coarse ones further out. Requires 2^Nc - 1 <= N.
MoveBlocking doubling_blocking(int nc, int N = 50);

}  // namespace empc::expl
