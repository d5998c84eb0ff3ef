#pragma once
// Evaluation of an ExplicitController in C++ (the reference for the C runtime and the compiler's
// verification): clamp theta onto the box, descend the tree, evaluate the leaf's law.
#include <Eigen/Dense>
#include <string>

#include "explicit/controller_table.hpp"

namespace empc::expl {

struct TreeLookup {
  int leaf = -1;         // node index of the leaf reached
  int law = -1;          // its law (-1 at a lattice leaf)
  int lattice = -1;      // its lattice (-1 at a law leaf)
  int depth = 0;         // plane tests made
  bool clamped = false;  // theta was outside the box
};

// Throws std::invalid_argument if theta has the wrong size or the tree is malformed on the path.
TreeLookup locate(const ExplicitController& controller, const Eigen::VectorXd& theta);

// The first move u0 = K theta + k at (clamped) theta; at a lattice leaf, the max-min of its laws'
// rows (controller_table.hpp, LatticeLeaf).
Eigen::VectorXd evaluate(const ExplicitController& controller, const Eigen::VectorXd& theta);

// The first move at the leaf `hit` (from locate) for t already clamped onto the box: its law, or
// its lattice's max-min.
Eigen::VectorXd evaluate_leaf(const ExplicitController& controller, const TreeLookup& hit,
                              const Eigen::VectorXd& t);

// A lattice leaf's value at t (already clamped onto the box). Throws std::invalid_argument on a
// malformed lattice (law index out of range, a mask naming no law or a bit beyond its laws).
Eigen::VectorXd evaluate_lattice(const ExplicitController& controller, const LatticeLeaf& lattice,
                                 const Eigen::VectorXd& t);

// Worst-case depth found by walking the whole tree; also checks its structure (indices in range,
// each node reached once, leaves with a valid law or lattice). Returns an empty string if valid,
// else why not, via `problem`.
int tree_depth(const ExplicitController& controller, std::string* problem = nullptr);

}  // namespace empc::expl
