#include "explicit/locate/tree_cells.hpp"

#include <algorithm>

#include "explicit/tolerances.hpp"
#include "mpqp/dense_lp.hpp"
#include "mpqp/lp.hpp"

namespace empc::expl {
namespace {

constexpr double kZeroRow = tol::kCellZeroRow;  // explicit/tolerances.hpp

class Descent {
 public:
  Descent(const ExplicitController& ctl, const std::vector<HalfSpace>& rows)
      : ctl_(ctl), box_(ctl), rows_(rows), p_(ctl.p()) {
    lo_.assign(static_cast<std::size_t>(p_), -1.0);
    hi_.assign(static_cast<std::size_t>(p_), 1.0);
  }

  void visit(int node, std::vector<HalfSpace>& path, std::vector<MetLeaf>& out) {
    const TreeNode& n = ctl_.nodes[static_cast<std::size_t>(node)];
    if (n.left < 0 && n.right < 0) {
      out.push_back({node, path});
      return;
    }
    HalfSpace split;
    if (!box_.to_unit(n.a, n.b, split)) {  // a zero plane: 0 <= b sends theta left
      visit(n.b >= 0 ? n.left : n.right, path, out);
      return;
    }
    for (double side : {1.0, -1.0}) {
      path.push_back({side * split.a, side * split.b});
      if (meets(path)) visit(side > 0 ? n.left : n.right, path, out);
      path.pop_back();
    }
  }

 private:
  bool meets(const std::vector<HalfSpace>& path) {
    lp_.reset(p_, lo_.data(), hi_.data());
    for (const HalfSpace& hs : rows_) lp_.add_row(hs.a.data(), hs.b);
    for (const HalfSpace& hs : path) lp_.add_row(hs.a.data(), hs.b);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(p_);
    return lp_.maximize(zero.data()).status != mpqp::DenseLpStatus::infeasible;
  }

  const ExplicitController& ctl_;
  UnitBox box_;
  const std::vector<HalfSpace>& rows_;
  int p_;
  std::vector<double> lo_, hi_;
  mpqp::DenseLp lp_;
};

}  // namespace

UnitBox::UnitBox(const ExplicitController& controller)
    : UnitBox(controller.theta_lb, controller.theta_ub) {}

UnitBox::UnitBox(const Eigen::VectorXd& theta_lb, const Eigen::VectorXd& theta_ub)
    : c(0.5 * (theta_lb + theta_ub)), h(0.5 * (theta_ub - theta_lb)) {}

bool UnitBox::to_unit(const Eigen::VectorXd& a_theta, double b_theta, HalfSpace& out) const {
  out.a = a_theta.cwiseProduct(h);
  out.b = b_theta - a_theta.dot(c);
  const double norm = out.a.norm();
  if (!(norm > kZeroRow)) return false;
  out.a /= norm;
  out.b /= norm;
  return true;
}

std::vector<HalfSpace> UnitBox::rows(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) const {
  std::vector<HalfSpace> out;
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    HalfSpace hs;
    if (to_unit(A.row(r).transpose(), b(r), hs)) out.push_back(std::move(hs));
  }
  return out;
}

double unit_box_radius(const mpqp::Region& region, const Eigen::VectorXd& theta_lb,
                       const Eigen::VectorXd& theta_ub) {
  const UnitBox box(theta_lb, theta_ub);
  const int p = static_cast<int>(box.c.size());
  const std::vector<HalfSpace> rows = box.rows(region.Ath, region.bth);
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m + 2 * p, p);
  Eigen::VectorXd b(A.rows());
  for (Eigen::Index r = 0; r < m; ++r) {
    A.row(r) = rows[static_cast<std::size_t>(r)].a.transpose();
    b(r) = rows[static_cast<std::size_t>(r)].b;
  }
  for (int q = 0; q < p; ++q) {  // the box, so the LP is bounded
    A(m + 2 * q, q) = 1.0;
    A(m + 2 * q + 1, q) = -1.0;
    b(m + 2 * q) = b(m + 2 * q + 1) = 1.0;
  }
  const Eigen::VectorXd hint = region.center.size() == p
                                   ? Eigen::VectorXd((region.center - box.c).cwiseQuotient(box.h))
                                   : Eigen::VectorXd::Zero(p);
  return mpqp::chebyshev_ball(A, b, hint, 10.0).radius;
}

std::vector<MetLeaf> leaves_meeting(const ExplicitController& controller,
                                    const std::vector<HalfSpace>& rows) {
  std::vector<MetLeaf> out;
  if (controller.nodes.empty()) return out;
  Descent descent(controller, rows);
  std::vector<HalfSpace> path;
  descent.visit(0, path, out);
  return out;
}

double law_error_in_cell(const ExplicitController& ctl, const MetLeaf& leaf,
                         const std::vector<HalfSpace>& rows, const Eigen::MatrixXd& K,
                         const Eigen::VectorXd& k, Eigen::VectorXd* worst) {
  const UnitBox box(ctl);
  const int p = ctl.p();
  const std::vector<double> lo(static_cast<std::size_t>(p), -1.0), hi(lo.size(), 1.0);
  mpqp::DenseLp lp;
  lp.reset(p, lo.data(), hi.data());
  for (const HalfSpace& hs : rows) lp.add_row(hs.a.data(), hs.b);
  for (const HalfSpace& hs : leaf.path) lp.add_row(hs.a.data(), hs.b);
  // A lattice's value is one of its laws' at every point: the largest of their errors bounds it.
  const TreeNode& node = ctl.nodes[leaf.node];
  std::vector<int> leaf_laws{node.law};
  if (node.lattice >= 0) leaf_laws = ctl.lattices[static_cast<std::size_t>(node.lattice)].laws;
  double out = 0;
  for (int index : leaf_laws) {
    const ExplicitLaw& law = ctl.laws[static_cast<std::size_t>(index)];
    const int nu = static_cast<int>(law.K.rows());
    const Eigen::MatrixXd dK = law.K - K.topRows(nu);
    for (int j = 0; j < nu; ++j)
      for (double sign : {1.0, -1.0}) {
        const Eigen::VectorXd obj = sign * dK.row(j).transpose().cwiseProduct(box.h);
        if (lp.maximize(obj.data()).status != mpqp::DenseLpStatus::optimal) continue;
        const Eigen::VectorXd theta =
            box.theta(Eigen::Map<const Eigen::VectorXd>(lp.x().data(), p));
        const Eigen::VectorXd u = K.topRows(nu) * theta + k.head(nu);
        const double e = (law.K * theta + law.k - u).cwiseAbs().maxCoeff() /
                         std::max(1.0, u.cwiseAbs().maxCoeff());
        if (worst && (worst->size() == 0 || e > out)) *worst = theta;
        out = std::max(out, e);
      }
  }
  return out;
}

}  // namespace empc::expl
