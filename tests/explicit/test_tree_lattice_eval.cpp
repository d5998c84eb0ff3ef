// The lattice leaf's evaluation (tree_eval.cpp): the max-min form gives a saturation exactly, and
// a malformed lattice is refused rather than read out of range.
#include <gtest/gtest.h>

#include <stdexcept>

#include "explicit/locate/tree_eval.hpp"

namespace empc::expl {
namespace {

ExplicitLaw law1(double slope, double offset) {
  ExplicitLaw law;
  law.K = Eigen::MatrixXd::Constant(1, 1, slope);
  law.k = Eigen::VectorXd::Constant(1, offset);
  return law;
}

// u(theta) = clamp(theta, 0, 0.5) on [-1, 1]: one leaf, laws 0, theta and 0.5, and the lattice
// max(l0, min(l1, l2)).
ExplicitController saturation() {
  ExplicitController c;
  c.theta_lb = Eigen::VectorXd::Constant(1, -1.0);
  c.theta_ub = Eigen::VectorXd::Constant(1, 1.0);
  c.laws = {law1(0, 0), law1(1, 0), law1(0, 0.5)};
  c.lattices = {LatticeLeaf{{0, 1, 2}, {{0b001, 0b110}}}};
  TreeNode leaf;
  leaf.lattice = 0;
  c.nodes = {leaf};
  return c;
}

TEST(TreeLatticeEval, MaxMinOfTheLeafLawsIsTheSaturation) {
  const ExplicitController c = saturation();
  for (double t = -1.5; t <= 1.5; t += 0.125) {
    const double expected = std::min(std::max(std::min(std::max(t, -1.0), 1.0), 0.0), 0.5);
    EXPECT_DOUBLE_EQ(evaluate(c, Eigen::VectorXd::Constant(1, t))(0), expected) << "theta " << t;
  }
  std::string problem;
  EXPECT_EQ(tree_depth(c, &problem), 0) << problem;
}

TEST(TreeLatticeEval, AMalformedLatticeIsRefused) {
  ExplicitController c = saturation();
  c.lattices[0].terms[0].push_back(0b1000);  // a bit beyond the leaf's three laws
  EXPECT_THROW(evaluate(c, Eigen::VectorXd::Zero(1)), std::invalid_argument);
  c = saturation();
  c.lattices[0].laws[2] = 7;  // no such law
  EXPECT_THROW(evaluate(c, Eigen::VectorXd::Zero(1)), std::invalid_argument);
  c = saturation();
  c.nodes[0].law = 1;  // a leaf naming both a law and a lattice
  EXPECT_THROW(evaluate(c, Eigen::VectorXd::Zero(1)), std::invalid_argument);
  std::string problem;
  EXPECT_LT(tree_depth(c, &problem), 0);
  EXPECT_FALSE(problem.empty());
}

}  // namespace
}  // namespace empc::expl
