#include "explicit/tree_eval.hpp"

#include <stdexcept>
#include <utility>
#include <vector>

namespace empc::expl {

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
  if (out.law < 0 || out.law >= static_cast<int>(controller.laws.size()))
    throw std::invalid_argument("locate: leaf " + std::to_string(i) + " has no valid law");
  return out;
}

Eigen::VectorXd evaluate(const ExplicitController& controller, const Eigen::VectorXd& theta) {
  const TreeLookup hit = locate(controller, theta);
  const ExplicitLaw& law = controller.laws[hit.law];
  const Eigen::VectorXd t = theta.cwiseMax(controller.theta_lb).cwiseMin(controller.theta_ub);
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
      if (node.law < 0 || node.law >= static_cast<int>(controller.laws.size()))
        return fail("leaf " + std::to_string(i) + " has no valid law");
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
