#include "explicit/locate/tree.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iterator>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "empc/blob_format.h"
#include "explicit/locate/tree_cells.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/locate/tree_lattice.hpp"
#include "explicit/locate/tree_slivers.hpp"
#include "explicit/tolerances.hpp"
#include "mpqp/dense_lp.hpp"
#include "mpqp/exact_lp.hpp"

namespace empc::expl {

namespace {

using mpqp::DenseLp;
using mpqp::DenseLpStatus;

// The stats read off the finished controller: lattices, the location's cost, bytes.
void finish_stats(const ExplicitController& ctl, TreeStats& st);

// Which sides of a plane a region (restricted to a cell) reaches.
enum Side : unsigned char { kNone = 0, kLeft = 1, kRight = 2, kBoth = 3 };

// A region in box-normalized coordinates s = (theta - c) / r, s in [-1, 1]^p, rows of unit norm.
struct Cell {
  std::vector<double> rows, rhs;        // m x p, row-major
  std::vector<int> facet_plane;         // sorted plane ids of its facets ...
  std::vector<signed char> facet_side;  // ... +1: region on a's <= b, -1: on a's >= b
  std::vector<double> lo, hi;           // outer bounding box
  std::vector<double> pts;  // points of the region (vertices found by the LPs), row-major
  int law = -1;
  double radius = 1;  // unit-box Chebyshev radius (computed only for lattice leaves)
};

// Distinct laws on each side of a plane, counted with stamps (no clearing between planes).
struct LawCounter {
  std::vector<unsigned> stamp[2];
  unsigned now = 0;
  int count[2] = {0, 0};
  void start() {
    ++now;
    count[0] = count[1] = 0;
  }
  void add(int law, int side) {
    std::vector<unsigned>& st = stamp[side];
    if (st.size() <= static_cast<std::size_t>(law)) st.resize(2 * law + 16, 0);
    if (st[law] != now) {
      st[law] = now;
      ++count[side];
    }
  }
};

LawCounter& law_counter() {
  thread_local LawCounter counter;
  return counter;
}

// A split's figures, counted over the regions of a cell (or of a sample of them).
struct SideCounts {
  int left = 0, right = 0, both = 0;  // regions reaching each side (a cut one counts in all three)
  int laws_left = 0, laws_right = 0;  // distinct first-move laws reaching each side
};

// Lower is better, compared lexicographically; a plane leaving one side empty is useless.
using Score = std::array<double, 4>;
constexpr Score kUseless = {1e300, 0, 0, 0};

// SplitRule::Regions: the larger side plus cut_weight times the regions on both sides (each cut
// region is counted twice, so this penalizes duplication: on local-facet partitions a weight of
// 1 gives trees with about half the nodes of TJB's pure balance, at similar depth); ties go to
// the plane leaving fewer distinct laws on its larger side.
// SplitRule::Laws (ParametricDAQP's rule, Arnström and Axehill): fewest distinct laws on the
// larger side, then fewest regions cut, then the smaller larger side, then fewest laws on the
// smaller side. A leaf needs one law, not one region, so regions are only counted to break ties.
Score score(const SideCounts& c, const TreeOptions& opt) {
  if (c.left == 0 || c.right == 0) return kUseless;
  if (opt.split_rule == SplitRule::Laws)
    return {static_cast<double>(std::max(c.laws_left, c.laws_right)), static_cast<double>(c.both),
            static_cast<double>(std::max(c.left, c.right)),
            static_cast<double>(std::min(c.laws_left, c.laws_right))};
  return {std::max(c.left, c.right) + opt.cut_weight * (c.left + c.right) +
              tol::kTreeLawTieWeight * std::max(c.laws_left, c.laws_right),
          0, 0, 0};
}

// Adds one region on side(s) `s` to the counts.
void count_side(SideCounts& c, LawCounter& laws, int law, Side s) {
  if (s & kLeft) {
    ++c.left;
    laws.add(law, 0);
  }
  if (s & kRight) {
    ++c.right;
    laws.add(law, 1);
  }
  if (s == kBoth) ++c.both;
  c.laws_left = laws.count[0];
  c.laws_right = laws.count[1];
}

struct PathStep {
  int plane;
  signed char side;  // +1: a's <= b, -1: a's >= b
};

struct Work {
  int node = 0, depth = 0;
  std::vector<int> regions;
  std::vector<PathStep> path;
};

// The result of processing one node.
struct Split {
  int plane = -1;  // -1: leaf
  int law = -1;
  bool unresolved = false;
  bool has_lattice = false;  // a lattice leaf (law unused)
  LatticeLeaf lattice;
  std::vector<int> left, right;
};

class Builder {
 public:
  Builder(const ReducedPartition& reduced, const TreeOptions& options)
      : reduced_(reduced), opt_(options), p_(static_cast<int>(reduced.theta_lb.size())) {
    centre_ = 0.5 * (reduced.theta_lb + reduced.theta_ub);
    half_ = 0.5 * (reduced.theta_ub - reduced.theta_lb);
    lo_box_.assign(p_, -1.0);
    hi_box_.assign(p_, 1.0);
  }

  TreeBuild run();

 private:
  // The controller's box and laws (one zero law for an empty partition), before any node.
  void start_controller(ExplicitController& ctl);
  // Node budget reached: the open cells of `level` become leaves with their most frequent law.
  void close_over_budget(const std::vector<Work>& level, ExplicitController& ctl,
                         TreeStats& st) const;
  // Node w.node becomes the leaf or the split sp; a split's two children are queued on next.
  void attach(const Work& w, Split& sp, ExplicitController& ctl, TreeStats& st,
              std::vector<Work>& next) const;
  // The build's counts into st (finish_stats adds what the finished controller shows).
  void count_stats(const ExplicitController& ctl, TreeStats& st) const;
  void normalize_regions();
  void bound_regions();
  // One node: a leaf (one law, a lattice, or unresolved) or the best plane and its two sides.
  Split process(const Work& work, bool inner_parallel);
  // The split's candidate planes: the cell's regions' facets not yet on the path.
  std::vector<int> candidates(const Work& work) const;
  // The candidates ranked by their estimated score, best first.
  std::vector<std::pair<Score, int>> rank(const Work& work, const std::vector<int>& cand,
                                          bool inner_parallel) const;
  // The best of `planes` scored exactly into split; false if none separates the cell's regions.
  bool split_by_best(const Work& work, const std::vector<int>& planes, bool inner_parallel,
                     Split& split);
  bool try_lattice(const Work& work, Split& split);
  int majority_law(const std::vector<int>& regs) const;
  // Exactly: max objective'x over the region, the path's half-spaces and the box, against rhs.
  mpqp::ExactLpAnswer exact_side(const Cell& cell, const std::vector<PathStep>& path,
                                 const double* objective, double rhs);
  bool reaches_beyond(const Cell& cell, const std::vector<PathStep>& path, const double* objective,
                      double rhs);
  // The LP over a region within the cell of `path`: the region's rows, then the path's
  // half-spaces, in the unit box (one order for every caller: the simplex's pivots depend on it).
  void load_cell(DenseLp& lp, const Cell& cell, const std::vector<PathStep>& path) const;
  // Exact sides of `region` for each of `planes` within the cell of `path`.
  void classify(int region, const std::vector<int>& planes, const std::vector<PathStep>& path,
                DenseLp& lp, Side* out);
  Side known_side(const Cell& cell, int plane) const;
  Side estimated_side(const Cell& cell, int plane) const;
  const double* plane_a(int id) const { return &plane_a_[static_cast<std::size_t>(id) * p_]; }
  void for_each(std::size_t n, bool parallel, const std::function<void(std::size_t)>& fn) const {
    if (parallel && n > 1)
      parallel_for(n, fn, opt_.threads);
    else
      for (std::size_t i = 0; i < n; ++i) fn(i);
  }

  const ReducedPartition& reduced_;
  TreeOptions opt_;
  int p_;
  Eigen::VectorXd centre_, half_;
  std::vector<double> lo_box_, hi_box_;
  std::vector<Cell> cells_;
  std::vector<double> plane_a_, plane_b_;
  std::atomic<long> lp_calls_{0};
  std::atomic<long> exact_lp_calls_{0};  // LPs decided exactly after a floating-point failure
  std::atomic<int> lattice_rejected_{0};
  ExplicitController laws_only_;  // the box and the laws, for the lattices (no nodes)
};

void Builder::normalize_regions() {
  std::multimap<double, int> plane_by_b;
  const int n = static_cast<int>(reduced_.regions.size());
  cells_.resize(n);
  std::vector<double> a(p_);
  for (int i = 0; i < n; ++i) {
    const LocatedRegion& reg = reduced_.regions[i];
    Cell& cell = cells_[i];
    cell.law = reg.law;
    std::vector<std::pair<int, signed char>> facets;
    for (int row = 0; row < reg.A.rows(); ++row) {
      // a_theta' theta <= b_theta  <=>  (a_theta .* r)' s <= b_theta - a_theta' c.
      double norm = 0, b = reg.b(row);
      for (int j = 0; j < p_; ++j) {
        a[j] = reg.A(row, j) * half_(j);
        b -= reg.A(row, j) * centre_(j);
        norm += a[j] * a[j];
      }
      norm = std::sqrt(norm);
      if (!(norm > tol::kTreeZeroRow)) continue;  // a zero row says nothing about theta
      double l1 = 0;
      int big = 0;
      for (int j = 0; j < p_; ++j) {
        a[j] /= norm;
        l1 += std::abs(a[j]);
        if (std::abs(a[j]) > std::abs(a[big])) big = j;
      }
      b /= norm;
      cell.rows.insert(cell.rows.end(), a.begin(), a.end());
      cell.rhs.push_back(b);
      // Planes that do not cross the open box (its faces among them) never split anything.
      if (std::abs(b) >= l1 - tol::kTreeOpenBox) continue;
      const signed char side = a[big] > 0 ? 1 : -1;
      // Neighbours compute their shared facet from different active sets, so its two copies
      // differ by rounding (docs/point_location.md, "Tolerances"): planes within side_tol of each
      // other over the box (|da|_1 + |db|) are one candidate, so the neighbour's own facet list
      // settles its side exactly instead of an LP that sees a sliver crossing.
      // The nearest such plane, and never one this region already has: a sliver's two long
      // facets lie within side_tol of each other (radius 1e-8 in the unit box), and as one
      // plane the sliver could not be told apart from either neighbour.
      const double key_b = side * b;
      int id = -1;
      double nearest = opt_.side_tol;
      for (auto it = plane_by_b.lower_bound(key_b - opt_.side_tol);
           it != plane_by_b.end() && it->first <= key_b + opt_.side_tol; ++it) {
        const double* q = plane_a(it->second);
        double dist = std::abs(plane_b_[it->second] - key_b);
        for (int j = 0; j < p_ && dist <= nearest; ++j) dist += std::abs(q[j] - side * a[j]);
        const bool own = std::any_of(facets.begin(), facets.end(),
                                     [&](const auto& f) { return f.first == it->second; });
        if (dist <= nearest && !own) {
          id = it->second;
          nearest = dist;
        }
      }
      if (id < 0) {
        id = static_cast<int>(plane_b_.size());
        for (int j = 0; j < p_; ++j) plane_a_.push_back(side * a[j]);
        plane_b_.push_back(key_b);
        plane_by_b.emplace(key_b, id);
      }
      facets.emplace_back(id, side);
    }
    std::sort(facets.begin(), facets.end());
    facets.erase(std::unique(facets.begin(), facets.end(),
                             [](auto& x, auto& y) { return x.first == y.first; }),
                 facets.end());
    for (auto& [id, side] : facets) {
      cell.facet_plane.push_back(id);
      cell.facet_side.push_back(side);
    }
  }
}

void Builder::bound_regions() {
  parallel_for(
      cells_.size(),
      [&](std::size_t i) {
        thread_local DenseLp lp;
        Cell& cell = cells_[i];
        load_cell(lp, cell, {});
        const int m = static_cast<int>(cell.rhs.size());
        cell.lo.assign(p_, -1.0);
        cell.hi.assign(p_, 1.0);
        std::vector<double> e(p_, 0.0);
        for (int j = 0; j < p_; ++j) {
          for (double sign : {1.0, -1.0}) {
            e[j] = sign;
            const auto res = lp.maximize(e.data());
            lp_calls_.fetch_add(1, std::memory_order_relaxed);
            // An LP failure keeps the box bound: the bounding box stays an outer bound.
            if (res.status != DenseLpStatus::optimal) continue;
            cell.pts.insert(cell.pts.end(), lp.x().begin(), lp.x().end());
            if (sign > 0)
              cell.hi[j] = std::min(1.0, res.value + tol::kTreeBoxPad);
            else
              cell.lo[j] = std::max(-1.0, -res.value - tol::kTreeBoxPad);
          }
          e[j] = 0.0;
        }
        if (opt_.lattice_max_laws > 1)
          cell.radius = unit_chebyshev({cell.rows.data(), cell.rhs.data(), m}, {}, {}, p_);
        // Their mean, an interior point when the region is full-dimensional.
        const std::size_t np = cell.pts.size() / p_;
        if (np > 0) {
          std::vector<double> mean(p_, 0.0);
          for (std::size_t k = 0; k < np; ++k)
            for (int j = 0; j < p_; ++j) mean[j] += cell.pts[k * p_ + j] / np;
          cell.pts.insert(cell.pts.end(), mean.begin(), mean.end());
        }
      },
      opt_.threads);
}

Side Builder::known_side(const Cell& cell, int plane) const {
  auto it = std::lower_bound(cell.facet_plane.begin(), cell.facet_plane.end(), plane);
  if (it != cell.facet_plane.end() && *it == plane)
    return cell.facet_side[it - cell.facet_plane.begin()] > 0 ? kLeft : kRight;
  // The bounding box decides when it lies on one side.
  const double* a = plane_a(plane);
  double mid = 0, spread = 0;
  for (int j = 0; j < p_; ++j) {
    mid += a[j] * 0.5 * (cell.lo[j] + cell.hi[j]);
    spread += std::abs(a[j]) * 0.5 * (cell.hi[j] - cell.lo[j]);
  }
  const double b = plane_b_[plane];
  if (mid + spread <= b + opt_.side_tol) return kLeft;
  if (mid - spread >= b - opt_.side_tol) return kRight;
  return kBoth;  // undecided
}

// The ranking's guess: the exact answer when the facets or the box give it, else the side(s) of
// the region's known points (an inner approximation: it may miss a crossing, never invent one).
Side Builder::estimated_side(const Cell& cell, int plane) const {
  const Side quick = known_side(cell, plane);
  if (quick != kBoth) return quick;
  const double* a = plane_a(plane);
  const double b = plane_b_[plane];
  bool left = false, right = false;
  const std::size_t np = cell.pts.size() / p_;
  for (std::size_t k = 0; k < np; ++k) {
    double v = 0;
    for (int j = 0; j < p_; ++j) v += a[j] * cell.pts[k * p_ + j];
    if (v < b - opt_.side_tol) left = true;
    if (v > b + opt_.side_tol) right = true;
  }
  if (!left && !right) return kLeft;
  return static_cast<Side>((left ? kLeft : 0) | (right ? kRight : 0));
}

void Builder::load_cell(DenseLp& lp, const Cell& cell, const std::vector<PathStep>& path) const {
  lp.reset(p_, lo_box_.data(), hi_box_.data());
  const int m = static_cast<int>(cell.rhs.size());
  for (int r = 0; r < m; ++r) lp.add_row(&cell.rows[static_cast<std::size_t>(r) * p_], cell.rhs[r]);
  std::vector<double> row(p_);
  for (const PathStep& step : path) {
    const double* a = plane_a(step.plane);
    for (int j = 0; j < p_; ++j) row[j] = step.side * a[j];
    lp.add_row(row.data(), step.side * plane_b_[step.plane]);
  }
}

void Builder::classify(int region, const std::vector<int>& planes,
                       const std::vector<PathStep>& path, DenseLp& lp, Side* out) {
  const Cell& cell = cells_[region];
  bool lp_ready = false;
  std::vector<double> c(p_);
  for (std::size_t q = 0; q < planes.size(); ++q) {
    const Side quick = known_side(cell, planes[q]);
    if (quick != kBoth) {
      out[q] = quick;
      continue;
    }
    if (!lp_ready) {
      load_cell(lp, cell, path);
      lp_ready = true;
    }
    const double* a = plane_a(planes[q]);
    const double b = plane_b_[planes[q]];
    for (int j = 0; j < p_; ++j) c[j] = -a[j];
    // Probe first the side the bounding box leans away from: a region mostly on the left is
    // often entirely there, and then one LP (its max) settles it.
    double mid = 0;
    for (int j = 0; j < p_; ++j) mid += a[j] * 0.5 * (cell.lo[j] + cell.hi[j]);
    const bool max_first = mid <= b;
    bool left = false, right = false, empty = false;
    for (int probe = 0; probe < 2; ++probe) {
      const bool probe_max = (probe == 0) == max_first;
      const auto res = lp.maximize(probe_max ? a : c.data());
      lp_calls_.fetch_add(1, std::memory_order_relaxed);
      bool reaches = false;
      if (res.status == DenseLpStatus::failed) {
        // The floating-point LP could not answer (it checks its optimum against the rows):
        // decide exactly, as the guide has it for decisions floating point is unsure of.
        const mpqp::ExactLpAnswer ans =
            exact_side(cell, path, probe_max ? a : c.data(),
                       probe_max ? b + opt_.side_tol : -(b - opt_.side_tol));
        if (ans == mpqp::ExactLpAnswer::Infeasible) {
          empty = true;
          break;
        }
        reaches = ans != mpqp::ExactLpAnswer::AtMost;
      } else if (res.status == DenseLpStatus::infeasible) {
        empty = true;
        break;
      } else {
        reaches = probe_max ? res.value > b + opt_.side_tol : -res.value < b - opt_.side_tol;
        // An optimum within kConfirmBand of the plane that says "not this side" is confirmed by a
        // second LP: the dictionary simplex can stop at a vertex on the plane that is not optimal.
        const double gap = probe_max ? res.value - b : -res.value - b;
        if (!reaches && std::abs(gap) < tol::kConfirmBand)
          reaches = reaches_beyond(cell, path, probe_max ? a : c.data(),
                                   probe_max ? b + opt_.side_tol : -(b - opt_.side_tol));
      }
      (probe_max ? right : left) = reaches;
      if (!reaches) break;  // entirely on the other side (it meets the cell, so it is there)
    }
    if (empty) {
      out[q] = kNone;
      continue;
    }
    if (!left && !right) {
      // One probe said "not on this side": the region is on the other one.
      (max_first ? left : right) = true;
    }
    out[q] = static_cast<Side>((left ? kLeft : 0) | (right ? kRight : 0));
  }
}

// Whether region ∩ cell ∩ {objective'x >= rhs} is non-empty: a phase-one question, which the
// simplex answers along another path than the maximization it confirms.
bool Builder::reaches_beyond(const Cell& cell, const std::vector<PathStep>& path,
                             const double* objective, double rhs) {
  thread_local DenseLp check;
  std::vector<double> row(p_);
  check.reset(p_, lo_box_.data(), hi_box_.data());
  for (int j = 0; j < p_; ++j) row[j] = -objective[j];
  check.add_row(row.data(), -rhs);
  for (const PathStep& step : path) {
    const double* a = plane_a(step.plane);
    for (int j = 0; j < p_; ++j) row[j] = step.side * a[j];
    check.add_row(row.data(), step.side * plane_b_[step.plane]);
  }
  const int m = static_cast<int>(cell.rhs.size());
  for (int r = 0; r < m; ++r)
    check.add_row(&cell.rows[static_cast<std::size_t>(r) * p_], cell.rhs[r]);
  lp_calls_.fetch_add(1, std::memory_order_relaxed);
  const auto res = check.maximize(objective);
  if (res.status == DenseLpStatus::failed)
    return exact_side(cell, path, objective, rhs) == mpqp::ExactLpAnswer::Above;
  return res.status == DenseLpStatus::optimal;
}

mpqp::ExactLpAnswer Builder::exact_side(const Cell& cell, const std::vector<PathStep>& path,
                                        const double* objective, double rhs) {
  exact_lp_calls_.fetch_add(1, std::memory_order_relaxed);
  const int m = static_cast<int>(cell.rhs.size());
  const int rows = m + static_cast<int>(path.size()) + 2 * p_;
  Eigen::MatrixXd G(rows, p_);
  Eigen::VectorXd h(rows);
  int r = 0;
  for (int i = 0; i < m; ++i, ++r) {
    for (int j = 0; j < p_; ++j) G(r, j) = cell.rows[static_cast<std::size_t>(i) * p_ + j];
    h(r) = cell.rhs[i];
  }
  for (const PathStep& step : path) {
    const double* a = plane_a(step.plane);
    for (int j = 0; j < p_; ++j) G(r, j) = step.side * a[j];
    h(r++) = step.side * plane_b_[step.plane];
  }
  for (int j = 0; j < p_; ++j)
    for (double sign : {1.0, -1.0}) {
      G.row(r).setZero();
      G(r, j) = sign;
      h(r++) = 1.0;
    }
  std::vector<int> all(static_cast<std::size_t>(rows));
  for (int i = 0; i < rows; ++i) all[static_cast<std::size_t>(i)] = i;
  return mpqp::exact_max_compare(G, h, all, Eigen::Map<const Eigen::VectorXd>(objective, p_), rhs);
}

Split Builder::process(const Work& work, bool inner_parallel) {
  Split split;
  const std::vector<int>& regs = work.regions;
  const int n = static_cast<int>(regs.size());
  bool one_law = true;
  for (int i = 1; i < n && one_law; ++i) one_law = cells_[regs[i]].law == cells_[regs[0]].law;
  if (one_law) {
    split.law = n > 0 ? cells_[regs[0]].law : 0;
    return split;
  }
  if (try_lattice(work, split)) return split;
  const std::vector<std::pair<Score, int>> ranked = rank(work, candidates(work), inner_parallel);

  // Exact scoring of the best-ranked candidates, batch after batch until one is usable.
  // The ranking is an inner estimate (it misses crossings), and misjudged planes near the root
  // are repeated in every subtree below, so a large cell scores more of its best-ranked planes
  // exactly: n / 2 of them, between kMinExact and exact_candidates (a smaller tree for the same
  // number of LPs, since it has fewer cells to process: docs/point_location.md, "Tolerances").
  constexpr int kMinExact = 4;
  const int exact =
      std::max(std::min(kMinExact, opt_.exact_candidates), std::min(opt_.exact_candidates, n / 2));
  const std::size_t batch = static_cast<std::size_t>(std::max(1, exact));
  for (std::size_t first = 0; first < ranked.size(); first += batch) {
    std::vector<int> planes;
    for (std::size_t q = first; q < std::min(ranked.size(), first + batch); ++q)
      planes.push_back(ranked[q].second);
    if (split_by_best(work, planes, inner_parallel, split)) return split;
  }

  // No plane separates what is left (overlapping or degenerate regions): the most frequent law.
  split.law = majority_law(regs);
  split.unresolved = true;
  return split;
}

std::vector<int> Builder::candidates(const Work& work) const {
  // The facets of the cell's regions not used on the path.
  std::vector<int> cand;
  for (int r : work.regions)
    cand.insert(cand.end(), cells_[r].facet_plane.begin(), cells_[r].facet_plane.end());
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  std::vector<int> used;
  for (const PathStep& s : work.path) used.push_back(s.plane);
  std::sort(used.begin(), used.end());
  std::vector<int> keep;
  std::set_difference(cand.begin(), cand.end(), used.begin(), used.end(), std::back_inserter(keep));
  return keep;
}

std::vector<std::pair<Score, int>> Builder::rank(const Work& work, const std::vector<int>& cand,
                                                 bool inner_parallel) const {
  // Cheap: on a sample of the regions, bounding boxes and own facets only (estimated_side).
  const std::vector<int>& regs = work.regions;
  const int n = static_cast<int>(regs.size());
  std::vector<int> sample;
  const int ns = std::min(n, std::max(1, opt_.approx_sample));
  for (int i = 0; i < ns; ++i) sample.push_back(regs[static_cast<std::size_t>(i) * n / ns]);
  std::vector<std::pair<Score, int>> ranked(cand.size());
  for_each(cand.size(), inner_parallel, [&](std::size_t q) {
    LawCounter& laws = law_counter();
    laws.start();
    SideCounts counts;
    for (int r : sample)
      count_side(counts, laws, cells_[r].law, estimated_side(cells_[r], cand[q]));
    ranked[q] = {score(counts, opt_), cand[q]};
  });
  std::sort(ranked.begin(), ranked.end());
  return ranked;
}

bool Builder::split_by_best(const Work& work, const std::vector<int>& planes, bool inner_parallel,
                            Split& split) {
  // Every region's exact sides of every plane (LPs), then the best score among the usable planes.
  const std::vector<int>& regs = work.regions;
  const int n = static_cast<int>(regs.size());
  const std::size_t np = planes.size();
  std::vector<Side> sides(static_cast<std::size_t>(n) * np);
  for_each(static_cast<std::size_t>(n), inner_parallel && n >= 32, [&](std::size_t i) {
    thread_local DenseLp lp;
    classify(regs[i], planes, work.path, lp, &sides[i * np]);
  });
  int best = -1;
  Score best_score = kUseless;
  for (std::size_t q = 0; q < np; ++q) {
    LawCounter& laws = law_counter();
    laws.start();
    SideCounts counts;
    for (int i = 0; i < n; ++i) count_side(counts, laws, cells_[regs[i]].law, sides[i * np + q]);
    if (counts.left == 0 || counts.right == 0) continue;
    const Score sc = score(counts, opt_);
    if (best < 0 || sc < best_score) {
      best = static_cast<int>(q);
      best_score = sc;
    }
  }
  if (best < 0) return false;
  split.plane = planes[best];
  for (int i = 0; i < n; ++i) {
    const Side s = sides[static_cast<std::size_t>(i) * np + best];
    if (s & kLeft) split.left.push_back(regs[i]);
    if (s & kRight) split.right.push_back(regs[i]);
  }
  return true;
}

// A cell of a few laws becomes a lattice leaf when the safeguard accepts it (tree_lattice.hpp).
bool Builder::try_lattice(const Work& work, Split& split) {
  if (opt_.lattice_max_laws < 2) return false;
  std::vector<int> laws;
  for (int r : work.regions) laws.push_back(cells_[r].law);
  std::sort(laws.begin(), laws.end());
  laws.erase(std::unique(laws.begin(), laws.end()), laws.end());
  if (static_cast<int>(laws.size()) > std::min(opt_.lattice_max_laws, kMaxLatticeLaws))
    return false;
  LatticeCell cell;
  for (const PathStep& step : work.path) {
    const double* a = plane_a(step.plane);
    for (int j = 0; j < p_; ++j) cell.rows.push_back(step.side * a[j]);
    cell.rhs.push_back(step.side * plane_b_[step.plane]);
  }
  for (int r : work.regions) {
    const Cell& c = cells_[r];
    // Slivers are left to the patches (tree_slivers.hpp), which see lattice leaves too.
    cell.regions.push_back({{c.rows.data(), c.rhs.data(), static_cast<int>(c.rhs.size())},
                            c.law,
                            c.radius >= opt_.sliver_radius,
                            &c.pts});
  }
  LatticeOptions lo;
  lo.band = opt_.side_tol;
  lo.check_tol = opt_.sliver_tol;
  LatticeResult res = build_lattice(laws_only_, cell, lo);
  lp_calls_.fetch_add(res.lp_calls, std::memory_order_relaxed);
  exact_lp_calls_.fetch_add(res.exact_lp_calls, std::memory_order_relaxed);
  if (!res.made) {
    lattice_rejected_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  split.has_lattice = true;
  split.lattice = std::move(res.leaf);
  return true;
}

int Builder::majority_law(const std::vector<int>& regs) const {
  std::map<int, int> count;
  for (int r : regs) ++count[cells_[r].law];
  if (count.empty()) return 0;
  return std::max_element(count.begin(), count.end(),
                          [](auto& x, auto& y) { return x.second < y.second; })
      ->first;
}

TreeBuild Builder::run() {
  const auto start = std::chrono::steady_clock::now();
  TreeBuild out;
  ExplicitController& ctl = out.controller;
  start_controller(ctl);
  normalize_regions();
  bound_regions();
  const unsigned threads = opt_.threads ? opt_.threads : default_threads();

  // Level by level from the root: each level's nodes are processed (in parallel), then their
  // children become the next level.
  Progress progress("tree", 0, "nodes", opt_.quiet);
  std::vector<Work> level(1);
  level[0].regions.resize(cells_.size());
  std::iota(level[0].regions.begin(), level[0].regions.end(), 0);
  ctl.nodes.emplace_back();
  TreeStats& st = out.stats;
  while (!level.empty()) {
    if (opt_.max_nodes > 0 &&
        static_cast<long>(ctl.nodes.size() + 2 * level.size()) > opt_.max_nodes) {
      close_over_budget(level, ctl, st);
      break;
    }
    std::vector<Split> splits(level.size());
    const bool by_node = level.size() >= 2 * static_cast<std::size_t>(threads);
    for_each(level.size(), by_node,
             [&](std::size_t i) { splits[i] = process(level[i], !by_node); });
    std::vector<Work> next;
    for (std::size_t i = 0; i < level.size(); ++i) attach(level[i], splits[i], ctl, st, next);
    level.swap(next);
    progress.note(std::to_string(ctl.nodes.size()) + " nodes");
  }
  progress.finish(std::to_string(ctl.nodes.size()) + " nodes, depth " + std::to_string(st.depth));
  count_stats(ctl, st);
  st.build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

void Builder::start_controller(ExplicitController& ctl) {
  ctl.theta_lb = reduced_.theta_lb;
  ctl.theta_ub = reduced_.theta_ub;
  ctl.laws = reduced_.laws;
  if (ctl.laws.empty()) {
    // An empty partition locates nothing; keep the format valid with one zero law.
    ExplicitLaw zero{Eigen::MatrixXd::Zero(reduced_.nu(), p_),
                     Eigen::VectorXd::Zero(reduced_.nu())};
    ctl.laws.push_back(zero);
  }
  laws_only_.theta_lb = ctl.theta_lb;
  laws_only_.theta_ub = ctl.theta_ub;
  laws_only_.laws = ctl.laws;
}

void Builder::close_over_budget(const std::vector<Work>& level, ExplicitController& ctl,
                                TreeStats& st) const {
  st.truncated = true;  // over budget: the open cells become leaves
  for (const Work& w : level) {
    TreeNode& node = ctl.nodes[w.node];
    node.law = majority_law(w.regions);
    node.a = Eigen::VectorXd::Zero(p_);
    ++st.leaves;
    ++st.unresolved_leaves;
    st.depth = std::max(st.depth, w.depth);
  }
}

void Builder::attach(const Work& w, Split& sp, ExplicitController& ctl, TreeStats& st,
                     std::vector<Work>& next) const {
  TreeNode& node = ctl.nodes[w.node];
  if (sp.plane < 0) {
    node.law = sp.law;
    node.a = Eigen::VectorXd::Zero(p_);
    if (sp.has_lattice) {
      node.law = -1;
      node.lattice = static_cast<int>(ctl.lattices.size());
      ctl.lattices.push_back(std::move(sp.lattice));
    }
    ++st.leaves;
    if (sp.unresolved) ++st.unresolved_leaves;
    st.depth = std::max(st.depth, w.depth);
    return;
  }
  // Back to theta: (a_s ./ r)' theta <= b_s + (a_s ./ r)' c.
  const double* a = plane_a(sp.plane);
  node.a.resize(p_);
  for (int j = 0; j < p_; ++j) node.a(j) = a[j] / half_(j);
  node.b = plane_b_[sp.plane] + node.a.dot(centre_);
  for (int side : {1, -1}) {
    Work child;
    child.node = static_cast<int>(ctl.nodes.size());
    child.depth = w.depth + 1;
    child.regions = std::move(side > 0 ? sp.left : sp.right);
    child.path = w.path;
    child.path.push_back({sp.plane, static_cast<signed char>(side)});
    // Indexed, not through `node`: emplace_back below may move the nodes.
    (side > 0 ? ctl.nodes[w.node].left : ctl.nodes[w.node].right) = child.node;
    ctl.nodes.emplace_back();
    next.push_back(std::move(child));
  }
}

void Builder::count_stats(const ExplicitController& ctl, TreeStats& st) const {
  st.regions = static_cast<int>(reduced_.region_law.size());
  st.located_regions = static_cast<int>(reduced_.regions.size());
  st.unique_laws = static_cast<int>(reduced_.laws.size());
  st.nodes = static_cast<int>(ctl.nodes.size());
  st.candidate_planes = static_cast<int>(plane_b_.size());
  st.lp_calls = lp_calls_.load();
  st.exact_lp_calls = exact_lp_calls_.load();
  st.lattice_rejected = lattice_rejected_.load();
  finish_stats(ctl, st);
}

void finish_stats(const ExplicitController& ctl, TreeStats& st) {
  st.lattice_leaves = static_cast<int>(ctl.lattices.size());
  st.lattice_most_laws = st.lattice_most_terms = 0;
  for (const LatticeLeaf& leaf : ctl.lattices) {
    st.lattice_most_laws = std::max(st.lattice_most_laws, static_cast<int>(leaf.laws.size()));
    int terms = 0;
    for (const auto& t : leaf.terms) terms += static_cast<int>(t.size());
    st.lattice_most_terms = std::max(st.lattice_most_terms, terms);
  }
  const LocationCost cost = location_cost(ctl);
  st.worst_multiply_adds = cost.multiply_adds;
  st.worst_comparisons = cost.comparisons;
  st.bytes_float64 = controller_bytes(ctl, 8);
  st.bytes_float32 = controller_bytes(ctl, 4);
}

}  // namespace

TreeBuild build_tree(const ReducedPartition& reduced, const TreeOptions& options) {
  Builder builder(reduced, options);
  return builder.run();
}

TreeBuild compile_explicit(const mpqp::Partition& partition, int nu, const ReduceOptions& reduce,
                           const TreeOptions& tree) {
  const ReducedPartition reduced = reduce_partition(partition, nu, reduce);
  TreeBuild out = build_tree(reduced, tree);
  if (reduce.merge || !(tree.sliver_radius > 0)) return out;
  std::vector<LocatedRegion> slivers;
  for (std::size_t i = 0; i < reduced.regions.size(); ++i)
    if (unit_box_radius(partition.regions[i], partition.theta_lb, partition.theta_ub) <
        tree.sliver_radius)
      slivers.push_back(reduced.regions[i]);
  const SliverPatch patch = patch_slivers(out.controller, slivers, tree.sliver_tol);
  if (patch.nodes_added == 0) return out;
  TreeStats& st = out.stats;
  st.slivers = patch.slivers;
  st.sliver_nodes = patch.nodes_added;
  st.nodes = static_cast<int>(out.controller.nodes.size());
  st.leaves += patch.nodes_added / 2;
  st.depth = tree_depth(out.controller);
  finish_stats(out.controller, st);
  return out;
}

namespace {

double rounded(double v, int scalar_bytes) {
  return scalar_bytes == 4 ? static_cast<double>(static_cast<float>(v)) : v;
}

// The blob's law values: EMPC_NU rows of [K_j, k_j] (blob_writer.cpp, law_values).
std::vector<double> law_key(const ExplicitLaw& law, int scalar_bytes) {
  std::vector<double> key;
  for (Eigen::Index j = 0; j < law.K.rows(); ++j) {
    for (Eigen::Index q = 0; q < law.K.cols(); ++q)
      key.push_back(rounded(law.K(j, q), scalar_bytes));
    key.push_back(rounded(law.k(j), scalar_bytes));
  }
  return key;
}

// A lattice leaf's words: header, 16-bit law indices, per output a 16-bit count and its masks.
// A lattice record of blob version 4 (docs/blob.md): a header word with the counts, then the
// 16-bit law indices two to a word, then the masks two to a word.
std::size_t lattice_bytes(const LatticeLeaf& leaf) {
  std::size_t masks = 0;
  for (const auto& t : leaf.terms) masks += t.size();
  return sizeof(std::uint32_t) * (1 + (leaf.laws.size() + 1) / 2 + (masks + 1) / 2);
}

}  // namespace

std::size_t controller_bytes(const ExplicitController& controller, int scalar_bytes) {
  return controller_storage(controller, scalar_bytes).bytes;
}

ControllerStorage controller_storage(const ExplicitController& controller, int scalar_bytes) {
  const std::size_t p = static_cast<std::size_t>(controller.p());
  const std::size_t s = static_cast<std::size_t>(scalar_bytes);
  std::set<std::vector<double>> planes, laws;
  std::size_t splits = 0, lattice_total = 0;
  for (const TreeNode& n : controller.nodes) {
    if (n.left >= 0 || n.right >= 0) {
      ++splits;
      std::vector<double> key;
      for (Eigen::Index q = 0; q < n.a.size(); ++q) key.push_back(rounded(n.a(q), scalar_bytes));
      key.push_back(rounded(n.b, scalar_bytes));
      planes.insert(std::move(key));
    } else if (n.lattice >= 0) {
      for (int law : controller.lattices[static_cast<std::size_t>(n.lattice)].laws)
        laws.insert(law_key(controller.laws[static_cast<std::size_t>(law)], scalar_bytes));
    } else if (n.law >= 0) {
      laws.insert(law_key(controller.laws[static_cast<std::size_t>(n.law)], scalar_bytes));
    }
  }
  // The writer stores each distinct record once per controller.
  std::set<std::pair<std::vector<int>, std::vector<std::vector<std::uint16_t>>>> records;
  for (const LatticeLeaf& leaf : controller.lattices)
    if (records.insert({leaf.laws, leaf.terms}).second) lattice_total += lattice_bytes(leaf);
  ControllerStorage out;
  out.splits = static_cast<int>(splits);
  out.hyperplanes = static_cast<int>(planes.size());
  out.laws = static_cast<int>(laws.size());
  out.lattice_bytes = lattice_total;
  out.bytes = 2 * p * s + planes.size() * (p + 1) * s +
              laws.size() * static_cast<std::size_t>(EMPC_NU) * (p + 1) * s +
              (splits * EMPC_TREE_WORDS + EMPC_CTRL_WORDS) * sizeof(std::uint32_t) + lattice_total +
              // the lattice words' share of the record-start bitmap (blob_format.h)
              (lattice_total / sizeof(std::uint32_t) + 31) / 32 * sizeof(std::uint32_t);
  return out;
}

LocationCost location_cost(const ExplicitController& controller) {
  LocationCost out;
  if (controller.nodes.empty()) return out;
  const long p = controller.p();
  const long nu = controller.laws.empty() ? EMPC_NU : controller.laws[0].k.size();
  std::vector<std::pair<int, int>> stack{{0, 0}};  // (node, depth)
  while (!stack.empty()) {
    const auto [i, d] = stack.back();
    stack.pop_back();
    const TreeNode& n = controller.nodes[static_cast<std::size_t>(i)];
    if (n.left >= 0 && n.right >= 0) {
      stack.push_back({n.left, d + 1});
      stack.push_back({n.right, d + 1});
      continue;
    }
    long laws = 1, comparisons = d;
    if (n.lattice >= 0) {
      const LatticeLeaf& leaf = controller.lattices[static_cast<std::size_t>(n.lattice)];
      laws = static_cast<long>(leaf.laws.size());
      for (const auto& t : leaf.terms) {
        for (std::uint16_t m : t) comparisons += std::popcount(static_cast<unsigned>(m)) - 1;
        comparisons += static_cast<long>(t.size()) - 1;
      }
    }
    out.levels = std::max(out.levels, d);
    out.multiply_adds = std::max(out.multiply_adds, d * p + laws * nu * (p + 1));
    out.comparisons = std::max(out.comparisons, comparisons);
  }
  return out;
}

}  // namespace empc::expl
