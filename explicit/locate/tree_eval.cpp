#include "explicit/locate/tree_eval.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace empc::expl {
namespace {

// A leaf names exactly one of a law and a lattice, in range.
bool valid_leaf(const ExplicitController& controller, const TreeNode& leaf) {
  const bool law = leaf.law >= 0 && leaf.law < static_cast<int>(controller.laws.size());
  const bool lattice =
      leaf.lattice >= 0 && leaf.lattice < static_cast<int>(controller.lattices.size());
  return (law && leaf.lattice < 0) || (lattice && leaf.law < 0);
}

}  // namespace

TreeLookup locate(const ExplicitController& controller, const Eigen::VectorXd& theta) {
  if (theta.size() != controller.p())
    throw std::invalid_argument("locate: theta has " + std::to_string(theta.size()) +
                                " entries, expected " + std::to_string(controller.p()));
  if (controller.nodes.empty()) throw std::invalid_argument("locate: the tree has no nodes");
  TreeLookup out;
  const Eigen::VectorXd t = theta.cwiseMax(controller.theta_lb).cwiseMin(controller.theta_ub);
  out.clamped = (t.array() != theta.array()).any();
  const int n = static_cast<int>(controller.nodes.size());
  int i = 0;
  while (true) {
    const TreeNode& node = controller.nodes[i];
    if (node.left < 0 && node.right < 0) break;
    if (node.left < 0 || node.right < 0 || node.left >= n || node.right >= n || out.depth > n)
      throw std::invalid_argument("locate: malformed tree at node " + std::to_string(i));
    i = node.a.dot(t) <= node.b ? node.left : node.right;
    ++out.depth;
  }
  out.leaf = i;
  out.law = controller.nodes[i].law;
  out.lattice = controller.nodes[i].lattice;
  if (!valid_leaf(controller, controller.nodes[i]))
    throw std::invalid_argument("locate: leaf " + std::to_string(i) + " has no valid law");
  return out;
}

Eigen::VectorXd evaluate_lattice(const ExplicitController& controller, const LatticeLeaf& lattice,
                                 const Eigen::VectorXd& t) {
  const int n = static_cast<int>(lattice.laws.size());
  if (n < 1 || n > kMaxLatticeLaws)
    throw std::invalid_argument("evaluate_lattice: " + std::to_string(n) + " laws");
  const int nu = static_cast<int>(controller.laws[0].k.size());
  if (static_cast<int>(lattice.terms.size()) != nu)
    throw std::invalid_argument("evaluate_lattice: terms for " +
                                std::to_string(lattice.terms.size()) + " outputs");
  // Every law's value first: a term is a min over some of them, the output the max of its terms.
  Eigen::MatrixXd value(nu, n);
  for (int i = 0; i < n; ++i) {
    const int law = lattice.laws[i];
    if (law < 0 || law >= static_cast<int>(controller.laws.size()))
      throw std::invalid_argument("evaluate_lattice: law index " + std::to_string(law));
    value.col(i) = controller.laws[law].K * t + controller.laws[law].k;
  }
  Eigen::VectorXd u(nu);
  for (int j = 0; j < nu; ++j) {
    if (lattice.terms[j].empty())
      throw std::invalid_argument("evaluate_lattice: no term for output " + std::to_string(j));
    double best = -std::numeric_limits<double>::infinity();
    for (const std::uint16_t mask : lattice.terms[j]) {
      if (mask == 0 || (n < 16 && (mask >> n) != 0))
        throw std::invalid_argument("evaluate_lattice: mask " + std::to_string(mask) + " for " +
                                    std::to_string(n) + " laws");
      double term = std::numeric_limits<double>::infinity();
      for (int i = 0; i < n; ++i)
        if (mask & (1u << i)) term = std::min(term, value(j, i));
      best = std::max(best, term);
    }
    u(j) = best;
  }
  return u;
}

Eigen::VectorXd evaluate(const ExplicitController& controller, const Eigen::VectorXd& theta) {
  const TreeLookup hit = locate(controller, theta);
  return evaluate_leaf(controller, hit,
                       theta.cwiseMax(controller.theta_lb).cwiseMin(controller.theta_ub));
}

Eigen::VectorXd evaluate_leaf(const ExplicitController& controller, const TreeLookup& hit,
                              const Eigen::VectorXd& t) {
  if (hit.lattice >= 0) return evaluate_lattice(controller, controller.lattices[hit.lattice], t);
  const ExplicitLaw& law = controller.laws[static_cast<std::size_t>(hit.law)];
  return law.K * t + law.k;
}

int tree_depth(const ExplicitController& controller, std::string* problem) {
  auto fail = [&](const std::string& why) {
    if (problem) *problem = why;
    return -1;
  };
  const int n = static_cast<int>(controller.nodes.size());
  if (n == 0) return fail("no nodes");
  std::vector<char> seen(n, 0);
  std::vector<std::pair<int, int>> stack{{0, 0}};
  int depth = 0;
  while (!stack.empty()) {
    const auto [i, d] = stack.back();
    stack.pop_back();
    if (i < 0 || i >= n) return fail("child index out of range");
    if (seen[i]) return fail("node " + std::to_string(i) + " reached twice");
    seen[i] = 1;
    const TreeNode& node = controller.nodes[i];
    if (node.left < 0 && node.right < 0) {
      if (!valid_leaf(controller, node))
        return fail("leaf " + std::to_string(i) + " has no valid law or lattice");
      depth = std::max(depth, d);
      continue;
    }
    if (node.a.size() != controller.p()) return fail("node " + std::to_string(i) + ": bad plane");
    stack.push_back({node.left, d + 1});
    stack.push_back({node.right, d + 1});
  }
  if (problem) problem->clear();
  return depth;
}

}  // namespace empc::expl
