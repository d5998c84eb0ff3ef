#pragma once
// Evaluation of an ExplicitController in C++ (the reference for the C runtime and the compiler's
// verification): clamp theta onto the box, descend the tree, evaluate the leaf's law.
#include <Eigen/Dense>
#include <string>

#include "explicit/controller_table.hpp"

namespace empc::expl {

struct TreeLookup {
  int leaf = -1;         // node index of the leaf reached
  int law = -1;          // its law
  int depth = 0;         // plane tests made
  bool clamped = false;  // theta was outside the box
};

// Throws std::invalid_argument if theta has the wrong size or the tree is malformed on the path.
TreeLookup locate(const ExplicitController& controller, const Eigen::VectorXd& theta);

// The first move u0 = K theta + k at (clamped) theta.
Eigen::VectorXd evaluate(const ExplicitController& controller, const Eigen::VectorXd& theta);

// Worst-case depth found by walking the whole tree; also checks its structure (indices in range,
// each node reached once, leaves with a valid law). Returns an empty string if valid, else why
// not, via `problem`.
int tree_depth(const ExplicitController& controller, std::string* problem = nullptr);

}  // namespace empc::expl
