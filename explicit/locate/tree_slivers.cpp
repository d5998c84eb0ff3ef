#include "explicit/locate/tree_slivers.hpp"

#include <algorithm>
#include <cmath>

#include "explicit/locate/tree_cells.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/tolerances.hpp"
#include "mpqp/dense_lp.hpp"
#include "mpqp/lp.hpp"

namespace empc::expl {
namespace {

constexpr double kRowMargin = tol::kSliverRowMargin;  // explicit/tolerances.hpp
// A leaf is patched when its cell holds a ball of this fraction of the sliver's radius.
constexpr double kCore = 0.5;

// Rows that are faces of the box: theta is clamped onto the box before the tree, so they never
// cut anything.
bool is_box_face(const HalfSpace& hs) {
  Eigen::Index j = 0;
  return std::abs(hs.a.cwiseAbs().maxCoeff(&j) - 1.0) <= kRowMargin && hs.b >= 1.0 - kRowMargin;
}

enum class Cut { Empty, Rows };

// What a leaf gives at theta: its law, or its lattice's max-min (a lattice's law is found
// without locating the sliver, so a lattice leaf is patched only where its value is wrong).
Eigen::VectorXd leaf_value(const ExplicitController& c, const TreeNode& leaf,
                           const Eigen::VectorXd& theta) {
  if (leaf.lattice >= 0)
    return evaluate_lattice(c, c.lattices[static_cast<std::size_t>(leaf.lattice)], theta);
  const ExplicitLaw& law = c.laws[static_cast<std::size_t>(leaf.law)];
  return law.K * theta + law.k;
}

// The sliver's rows that cut the leaf's cell (indices into rows); Empty when the LP finds
// cell ∩ sliver empty after all.
Cut cutting_rows(const std::vector<HalfSpace>& rows, const MetLeaf& leaf, int p,
                 std::vector<int>& out) {
  const std::vector<double> lo(static_cast<std::size_t>(p), -1.0), hi(lo.size(), 1.0);
  mpqp::DenseLp lp;
  out.clear();
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (is_box_face(rows[r])) continue;
    lp.reset(p, lo.data(), hi.data());
    for (const HalfSpace& hs : leaf.path) lp.add_row(hs.a.data(), hs.b);
    for (std::size_t q = 0; q < rows.size(); ++q)
      if (q != r) lp.add_row(rows[q].a.data(), rows[q].b);
    const mpqp::DenseLpResult res = lp.maximize(rows[r].a.data());
    if (res.status == mpqp::DenseLpStatus::infeasible) return Cut::Empty;
    if (res.status != mpqp::DenseLpStatus::optimal || res.value > rows[r].b - kRowMargin)
      out.push_back(static_cast<int>(r));
  }
  return Cut::Rows;
}

// Chebyshev ball of the rows (and the paths' half-spaces) inside the unit box.
mpqp::Ball ball(const std::vector<HalfSpace>& rows, const std::vector<HalfSpace>& path, int p) {
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size() + path.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m + 2 * p, p);
  Eigen::VectorXd b(A.rows());
  Eigen::Index r = 0;
  for (const auto* set : {&rows, &path})
    for (const HalfSpace& hs : *set) {
      A.row(r) = hs.a.transpose();
      b(r++) = hs.b;
    }
  for (int q = 0; q < p; ++q) {
    A(m + 2 * q, q) = 1.0;
    A(m + 2 * q + 1, q) = -1.0;
    b(m + 2 * q) = b(m + 2 * q + 1) = 1.0;
  }
  return mpqp::chebyshev_ball(A, b, Eigen::VectorXd::Zero(p), 10.0);
}

// The deepest point of the sliver that lies in the leaf's cell: maximizes r over (s, r) with the
// r-ball around s inside the sliver (and the box) and s itself in the cell. A cell that holds
// such a point at depth r holds part of the sliver's core, however thin its own piece: a sliver
// is long, its Chebyshev centres form a spine that crosses many cells, and a ball inside
// sliver ∩ cell (the piece's own radius) misses the cells the spine crosses near their walls.
struct CorePoint {
  bool found = false;
  double depth = 0;
  Eigen::VectorXd s;
};
// `start`: a point of sliver ∩ cell (the piece's Chebyshev centre), where the LP starts at r = -1.
CorePoint core_point(const std::vector<HalfSpace>& rows, const std::vector<HalfSpace>& path,
                     const Eigen::VectorXd& start) {
  const Eigen::Index p = start.size();
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size() + path.size()) + 2 * p + 1;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, p + 1);
  Eigen::VectorXd b(m);
  Eigen::Index r = 0;
  for (const HalfSpace& hs : rows) {
    A.row(r).head(p) = hs.a.transpose();
    A(r, p) = hs.a.norm();
    b(r++) = hs.b;
  }
  for (Eigen::Index q = 0; q < p; ++q)
    for (double sign : {-1.0, 1.0}) {
      A(r, q) = sign;
      A(r, p) = 1.0;
      b(r++) = 1.0;
    }
  for (const HalfSpace& hs : path) {
    A.row(r).head(p) = hs.a.transpose();
    b(r++) = hs.b;
  }
  A(r, p) = 1.0;  // the LP is bounded
  b(r) = 10.0;
  Eigen::VectorXd x0(p + 1), c = Eigen::VectorXd::Zero(p + 1);
  x0 << start, -1.0;
  c(p) = -1.0;
  const mpqp::LpResult res = mpqp::solve_lp(c, A, b, x0);
  CorePoint out;
  if (res.status != mpqp::LpStatus::Optimal) return out;
  out.found = true;
  out.depth = res.x(p);
  out.s = res.x.head(p);
  return out;
}

// Whether the leaf's law is wrong in the core of the sliver within its cell: at the sliver's own
// Chebyshev centre when the cell holds it, or at the sliver's deepest point in the cell when that
// point lies at least kCore times the sliver's radius inside it. Cells that meet the sliver only
// along its boundary (within the tree's side_tol, the sliver being thinner) hold no such point;
// patching those too multiplied the nodes by 5 to 200.
bool wrong_in_core(const ExplicitController& c, const UnitBox& box, const MetLeaf& leaf,
                   const std::vector<HalfSpace>& rows, const mpqp::Ball& sliver,
                   const ExplicitLaw& law, double tol) {
  const double sliver_radius = sliver.radius;
  const TreeNode& node = c.nodes[static_cast<std::size_t>(leaf.node)];
  auto wrong_at = [&](const Eigen::VectorXd& s) {
    const Eigen::VectorXd theta = box.theta(s);
    const Eigen::VectorXd u = law.K * theta + law.k;
    const double e = (leaf_value(c, node, theta) - u).cwiseAbs().maxCoeff() /
                     std::max(1.0, u.cwiseAbs().maxCoeff());
    return e > tol;
  };
  // A long sliver's Chebyshev centres form a segment (its spine), and a lattice leaf's error
  // varies along it: the piece's centre below is one point of that segment, where the lattice may
  // be right while it is wrong at the sliver's own centre, the point verify checks (a lattice leaf
  // of the one-lp experiment was right at the one and 0.128 off at the other).
  const bool holds_centre =
      sliver.radius >= 0 && sliver.center.size() == c.p() &&
      std::all_of(leaf.path.begin(), leaf.path.end(),
                  [&](const HalfSpace& hs) { return hs.a.dot(sliver.center) <= hs.b; });
  if (holds_centre && wrong_at(sliver.center)) return true;
  const mpqp::Ball piece = ball(rows, leaf.path, c.p());
  if (piece.radius >= kCore * sliver_radius && wrong_at(piece.center)) return true;
  if (!(piece.radius >= 0)) return false;
  const CorePoint core = core_point(rows, leaf.path, piece.center);
  return core.found && core.depth >= kCore * sliver_radius && wrong_at(core.s);
}

// A leaf naming `law`, or (law -1) the lattice `lattice` (a patched lattice leaf's outside).
int add_leaf(ExplicitController& c, int law, int lattice = -1) {
  TreeNode leaf;
  leaf.a = Eigen::VectorXd::Zero(c.p());
  leaf.law = law;
  leaf.lattice = lattice;
  c.nodes.push_back(leaf);
  return static_cast<int>(c.nodes.size()) - 1;
}

// Leaf `node` becomes: row 1 ? (row 2 ? ... sliver law : leaf law) : leaf law.
void chain(ExplicitController& c, const UnitBox& box, int node, const std::vector<HalfSpace>& rows,
           const std::vector<int>& cut, int sliver_law, SliverPatch& stats) {
  const int outside_law = c.nodes[static_cast<std::size_t>(node)].law;
  const int outside_lattice = c.nodes[static_cast<std::size_t>(node)].lattice;
  int at = node;
  for (std::size_t i = 0; i < cut.size(); ++i) {
    const HalfSpace& hs = rows[static_cast<std::size_t>(cut[i])];
    const Eigen::VectorXd a = hs.a.cwiseQuotient(box.h);  // back to theta
    const double b = hs.b + a.dot(box.c);
    const int inside = i + 1 < cut.size() ? add_leaf(c, -1) : add_leaf(c, sliver_law);
    const int outside = add_leaf(c, outside_law, outside_lattice);
    TreeNode& n = c.nodes[static_cast<std::size_t>(at)];
    n.a = a;
    n.b = b;
    n.law = -1;
    n.lattice = -1;
    n.left = inside;
    n.right = outside;
    stats.nodes_added += 2;
    at = inside;
  }
}

}  // namespace

SliverPatch patch_slivers(ExplicitController& c, const std::vector<LocatedRegion>& slivers,
                          double tol) {
  SliverPatch stats;
  const UnitBox box(c);
  std::vector<int> cut;
  for (const LocatedRegion& s : slivers) {
    const std::vector<HalfSpace> rows = box.rows(s.A, s.b);
    const ExplicitLaw& law = c.laws[static_cast<std::size_t>(s.law)];
    const mpqp::Ball whole = ball(rows, {}, c.p());
    bool patched = false;
    for (const MetLeaf& leaf : leaves_meeting(c, rows)) {
      if (c.nodes[static_cast<std::size_t>(leaf.node)].law == s.law ||
          !wrong_in_core(c, box, leaf, rows, whole, law, tol))
        continue;
      if (cutting_rows(rows, leaf, c.p(), cut) == Cut::Empty) continue;
      patched = true;
      ++stats.leaves_patched;
      if (cut.empty()) {  // the cell lies inside the sliver
        c.nodes[static_cast<std::size_t>(leaf.node)].law = s.law;
        c.nodes[static_cast<std::size_t>(leaf.node)].lattice = -1;
      } else {
        chain(c, box, leaf.node, rows, cut, s.law, stats);
      }
    }
    stats.slivers += patched;
  }
  return stats;
}

}  // namespace empc::expl
