#pragma once
// Greedy merging of regions that share a first-move law into fewer convex pieces: two pieces
// with the same law that meet along a common facet are replaced by their union whenever that
// union is convex, until no such pair is left. Convexity is decided exactly (up to a 1e-9
// tolerance in box-normalized units) with the envelope test of Bemporad, Fukuda and Torrisi
// (2001): P u Q is convex iff env(P, Q) = P u Q, where env(P, Q) keeps the rows of P valid on
// Q and the rows of Q valid on P; env \ P lies in Q iff, for each row a_i'x <= b_i of P not in
// the envelope, env n {a_i'x >= b_i} satisfies every row of Q not in the envelope (one LP per
// pair of such rows). The merged piece is the envelope with redundant rows removed.
// Fewer pieces mean fewer facets for the tree to choose from and fewer regions cut by a split.
#include <Eigen/Dense>
#include <vector>

namespace empc::expl {

struct MergePiece {
  Eigen::MatrixXd A;  // A theta <= b, irredundant
  Eigen::VectorXd b;
  int law = -1;
  std::vector<int> members;  // input regions it is the union of
};

// regions_A/b: the input regions' H-representations over theta; law: their law indices.
std::vector<MergePiece> merge_regions(const std::vector<Eigen::MatrixXd>& regions_A,
                                      const std::vector<Eigen::VectorXd>& regions_b,
                                      const std::vector<int>& law, const Eigen::VectorXd& theta_lb,
                                      const Eigen::VectorXd& theta_ub);

}  // namespace empc::expl
