#pragma once
// Rows of an mpQP that are positive multiples of an earlier row, [A_i, b_i, B_i] = c [A_j, b_j,
// B_j] with c > 0: the same constraint. Active sets with either row describe the same critical
// region, so the solver keeps the first row of each group only (and the brute-force count does
// the same), which gives every region one active set.
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::mpqp {

// first[i] = the lowest index j with row j a positive multiple of row i (j = i when none).
std::vector<int> first_of_duplicates(const Problem& problem, double rel_tol = 1e-12);

// The problem without its duplicate rows; kept[r] = the original index of row r.
Problem without_duplicate_rows(const Problem& problem, std::vector<int>& kept);

}  // namespace empc::mpqp
