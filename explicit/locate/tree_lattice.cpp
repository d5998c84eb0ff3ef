#include "explicit/locate/tree_lattice.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>

#include "explicit/locate/tree_eval.hpp"
#include "explicit/tolerances.hpp"
#include "mpqp/dense_lp.hpp"
#include "mpqp/exact_lp.hpp"

namespace empc::expl {
namespace {

using mpqp::DenseLp;
using mpqp::DenseLpStatus;

// Its tolerances (kLatticeOrder, kLatticeFlat, kConfirmBand, kLatticeOvershootRange) are in
// explicit/tolerances.hpp.
using tol::kConfirmBand;
constexpr double kOrderTol = tol::kLatticeOrder;
constexpr double kFlat = tol::kLatticeFlat;
constexpr double kOvershootRange = tol::kLatticeOvershootRange;

// A law in s: u = K s + k.
struct UnitLaw {
  Eigen::MatrixXd K;
  Eigen::VectorXd k;
};

enum class Order { Member, Not, Empty };

class LatticeBuilder {
 public:
  LatticeBuilder(const ExplicitController& c, const LatticeCell& cell, const LatticeOptions& o)
      : ctl_(c), cell_(cell), opt_(o), p_(c.p()) {
    centre_ = 0.5 * (c.theta_lb + c.theta_ub);
    half_ = 0.5 * (c.theta_ub - c.theta_lb);
    lo_.assign(static_cast<std::size_t>(p_), -1.0);
    hi_.assign(static_cast<std::size_t>(p_), 1.0);
  }

  LatticeResult run();

 private:
  void load(DenseLp& lp, const LatticeRegion& region) const;
  Order order(int region, int j, int law);
  mpqp::ExactLpAnswer exact(const LatticeRegion& region, const Eigen::VectorXd& objective,
                            double rhs);
  bool below_somewhere(const LatticeRegion& region, const Eigen::VectorXd& d, double rhs);
  std::vector<std::uint16_t> masks(int j);
  void compact();
  void check();
  void add_known_points(const std::vector<double>& known,
                        std::vector<std::vector<double>>& points) const;
  bool overshoot_points(int region, std::vector<std::vector<double>>& points);
  double error_at(int region, const std::vector<double>& s) const;

  const ExplicitController& ctl_;
  const LatticeCell& cell_;
  LatticeOptions opt_;
  int p_;
  Eigen::VectorXd centre_, half_;
  std::vector<double> lo_, hi_;
  std::vector<int> laws_;                      // the cell's distinct laws
  std::map<int, int> bit_;                     // law -> its bit in the masks
  std::vector<UnitLaw> unit_;                  // per law of laws_
  std::vector<char> empty_;                    // per region: nothing left inside the band
  std::vector<std::vector<double>> vertices_;  // per region: the order LPs' optima
  DenseLp lp_;
  LatticeResult out_;
};

// Region i's rows pulled in by the band, and the cell's path.
void LatticeBuilder::load(DenseLp& lp, const LatticeRegion& region) const {
  lp.reset(p_, lo_.data(), hi_.data());
  for (int r = 0; r < region.poly.m; ++r)
    lp.add_row(region.poly.rows + static_cast<std::size_t>(r) * p_, region.poly.rhs[r] - opt_.band);
  const int path = static_cast<int>(cell_.rhs.size());
  for (int r = 0; r < path; ++r)
    lp.add_row(&cell_.rows[static_cast<std::size_t>(r) * p_], cell_.rhs[r]);
}

// Exactly: max objective's over the loaded polytope (and the box) against rhs.
mpqp::ExactLpAnswer LatticeBuilder::exact(const LatticeRegion& region,
                                          const Eigen::VectorXd& objective, double rhs) {
  ++out_.exact_lp_calls;
  const int m = region.poly.m, path = static_cast<int>(cell_.rhs.size());
  const int rows = m + path + 2 * p_;
  Eigen::MatrixXd G(rows, p_);
  Eigen::VectorXd h(rows);
  int r = 0;
  for (int i = 0; i < m; ++i, ++r) {
    for (int q = 0; q < p_; ++q) G(r, q) = region.poly.rows[static_cast<std::size_t>(i) * p_ + q];
    h(r) = region.poly.rhs[i] - opt_.band;
  }
  for (int i = 0; i < path; ++i, ++r) {
    for (int q = 0; q < p_; ++q) G(r, q) = cell_.rows[static_cast<std::size_t>(i) * p_ + q];
    h(r) = cell_.rhs[static_cast<std::size_t>(i)];
  }
  for (int q = 0; q < p_; ++q)
    for (double sign : {1.0, -1.0}) {
      G.row(r).setZero();
      G(r, q) = sign;
      h(r++) = 1.0;
    }
  std::vector<int> all(static_cast<std::size_t>(rows));
  for (int i = 0; i < rows; ++i) all[static_cast<std::size_t>(i)] = i;
  return mpqp::exact_max_compare(G, h, all, objective, rhs);
}

// Whether d's < rhs somewhere in the region (band) ∩ cell: a phase-one question, answered
// along another path than the minimization it confirms; exact when the LP fails.
bool LatticeBuilder::below_somewhere(const LatticeRegion& region, const Eigen::VectorXd& d,
                                     double rhs) {
  thread_local DenseLp check;
  load(check, region);
  const double norm = d.norm();
  const Eigen::VectorXd row = d / norm;
  check.add_row(row.data(), rhs / norm);
  ++out_.lp_calls;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(p_);
  const auto res = check.maximize(zero.data());
  if (res.status == DenseLpStatus::failed)
    return exact(region, -d, -rhs) == mpqp::ExactLpAnswer::Above;
  return res.status == DenseLpStatus::optimal;
}

// Whether law `law` (an index into laws_) is >= region i's law on output j over region i ∩ cell
// (lp_ holds that polytope).
Order LatticeBuilder::order(int i, int j, int law) {
  const LatticeRegion& region = cell_.regions[static_cast<std::size_t>(i)];
  const UnitLaw& own = unit_[static_cast<std::size_t>(bit_.at(region.law))];
  const UnitLaw& other = unit_[static_cast<std::size_t>(law)];
  const Eigen::VectorXd d = (other.K.row(j) - own.K.row(j)).transpose();
  const double e = other.k(j) - own.k(j);
  if (d.lpNorm<1>() <= kFlat) return e >= -kOrderTol ? Order::Member : Order::Not;
  const double norm = d.norm();
  const Eigen::VectorXd objective = -d / norm;
  const auto res = lp_.maximize(objective.data());
  ++out_.lp_calls;
  if (res.status == DenseLpStatus::infeasible) return Order::Empty;
  if (res.status == DenseLpStatus::failed) {
    // min d's + e >= -tol  <=>  max (-d)'s <= e + tol.
    const mpqp::ExactLpAnswer ans = exact(region, -d, e + kOrderTol);
    if (ans == mpqp::ExactLpAnswer::Infeasible) return Order::Empty;
    return ans == mpqp::ExactLpAnswer::AtMost ? Order::Member : Order::Not;
  }
  vertices_[static_cast<std::size_t>(i)].insert(vertices_[static_cast<std::size_t>(i)].end(),
                                                lp_.x().begin(), lp_.x().end());
  const double minimum = -res.value * norm + e;
  if (minimum < -kOrderTol) return Order::Not;  // a feasible point below: certain
  // The simplex can stop at a vertex that is not optimal (tree.cpp, kConfirmBand): a "member"
  // near the threshold is confirmed.
  if ((minimum + kOrderTol) / norm < kConfirmBand && below_somewhere(region, d, -kOrderTol - e))
    return Order::Not;
  return Order::Member;
}

// The masks of output j: per region, its law and the laws above it there; then no duplicate and
// no superset of another (its min is never above the subset's).
std::vector<std::uint16_t> LatticeBuilder::masks(int j) {
  const int n = static_cast<int>(cell_.regions.size());
  const int nl = static_cast<int>(laws_.size());
  std::vector<std::uint16_t> out;
  for (int i = 0; i < n; ++i) {
    if (empty_[static_cast<std::size_t>(i)]) continue;
    load(lp_, cell_.regions[static_cast<std::size_t>(i)]);
    const int own = bit_.at(cell_.regions[static_cast<std::size_t>(i)].law);
    std::uint16_t mask = static_cast<std::uint16_t>(1u << own);
    for (int k = 0; k < nl && !empty_[static_cast<std::size_t>(i)]; ++k) {
      if (k == own) continue;
      const Order o = order(i, j, k);
      if (o == Order::Empty) empty_[static_cast<std::size_t>(i)] = 1;
      if (o == Order::Member) mask = static_cast<std::uint16_t>(mask | (1u << k));
    }
    if (!empty_[static_cast<std::size_t>(i)]) out.push_back(mask);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  std::vector<std::uint16_t> kept;
  for (std::uint16_t a : out) {
    const bool superset = std::any_of(out.begin(), out.end(),
                                      [a](std::uint16_t b) { return b != a && (a & b) == b; });
    if (!superset) kept.push_back(a);
  }
  return kept;
}

// Laws no mask names are dropped and the bits renumbered.
void LatticeBuilder::compact() {
  LatticeLeaf& leaf = out_.leaf;
  unsigned used = 0;
  for (const auto& t : leaf.terms)
    for (std::uint16_t m : t) used |= m;
  std::vector<int> new_bit(laws_.size(), -1);
  std::vector<int> laws;
  for (std::size_t k = 0; k < laws_.size(); ++k)
    if (used & (1u << k)) {
      new_bit[k] = static_cast<int>(laws.size());
      laws.push_back(laws_[k]);
    }
  for (auto& t : leaf.terms)
    for (std::uint16_t& m : t) {
      unsigned renamed = 0;
      for (std::size_t k = 0; k < laws_.size(); ++k)
        if (m & (1u << k)) renamed |= 1u << new_bit[k];
      m = static_cast<std::uint16_t>(renamed);
    }
  leaf.laws = std::move(laws);
}

// verify's error of the lattice against region i's own law at s.
double LatticeBuilder::error_at(int i, const std::vector<double>& s) const {
  const Eigen::VectorXd theta =
      centre_ + half_.cwiseProduct(Eigen::Map<const Eigen::VectorXd>(s.data(), p_));
  const ExplicitLaw& law =
      ctl_.laws[static_cast<std::size_t>(cell_.regions[static_cast<std::size_t>(i)].law)];
  const Eigen::VectorXd u = law.K * theta + law.k;
  const Eigen::VectorXd v = evaluate_lattice(ctl_, out_.leaf, theta);
  return (v - u).lpNorm<Eigen::Infinity>() / std::max(1.0, u.lpNorm<Eigen::Infinity>());
}

// Where each term exceeds region i's law the most on region i (band) ∩ cell, one LP per term:
// maximize z subject to z <= l_k,j(s) - l_i,j(s) for the term's laws k (a min of affine
// functions is concave). A term above the region's law anywhere there is above it at that point
// (the lattice is at least the term), so checking these points checks the whole region for a
// value too high; too low is ruled out by the order LPs (kOrderTol). False when an LP fails.
bool LatticeBuilder::overshoot_points(int i, std::vector<std::vector<double>>& points) {
  const LatticeRegion& region = cell_.regions[static_cast<std::size_t>(i)];
  const UnitLaw& own = unit_[static_cast<std::size_t>(bit_.at(region.law))];
  const std::size_t n = static_cast<std::size_t>(p_) + 1;
  std::vector<double> lo(lo_), hi(hi_), row(n), objective(n, 0.0);
  lo.push_back(-kOvershootRange);
  hi.push_back(kOvershootRange);
  objective[n - 1] = 1.0;
  const int path = static_cast<int>(cell_.rhs.size());
  const auto add = [&](DenseLp& lp, const double* a, double b) {
    std::copy(a, a + p_, row.begin());
    row[n - 1] = 0.0;
    lp.add_row(row.data(), b);
  };
  for (std::size_t j = 0; j < out_.leaf.terms.size(); ++j)
    for (const std::uint16_t mask : out_.leaf.terms[j]) {
      lp_.reset(p_ + 1, lo.data(), hi.data());
      for (int r = 0; r < region.poly.m; ++r)
        add(lp_, region.poly.rows + static_cast<std::size_t>(r) * p_,
            region.poly.rhs[r] - opt_.band);
      for (int r = 0; r < path; ++r)
        add(lp_, &cell_.rows[static_cast<std::size_t>(r) * p_], cell_.rhs[r]);
      for (std::size_t b = 0; b < out_.leaf.laws.size(); ++b) {
        if (!(mask & (1u << b))) continue;
        // z - (K_k - K_i)_j s <= (k_k - k_i)_j, scaled to a unit row.
        const UnitLaw& other = unit_[static_cast<std::size_t>(bit_.at(out_.leaf.laws[b]))];
        const Eigen::VectorXd d =
            (other.K.row(static_cast<Eigen::Index>(j)) - own.K.row(static_cast<Eigen::Index>(j)))
                .transpose();
        const double norm = std::sqrt(d.squaredNorm() + 1.0);
        for (int q = 0; q < p_; ++q) row[static_cast<std::size_t>(q)] = -d(q) / norm;
        row[n - 1] = 1.0 / norm;
        lp_.add_row(
            row.data(),
            (other.k(static_cast<Eigen::Index>(j)) - own.k(static_cast<Eigen::Index>(j))) / norm);
      }
      ++out_.lp_calls;
      const auto res = lp_.maximize(objective.data());
      if (res.status == DenseLpStatus::infeasible) continue;  // below -kOvershootRange everywhere
      if (res.status == DenseLpStatus::failed) return false;
      points.emplace_back(lp_.x().begin(), lp_.x().begin() + p_);
    }
  return true;
}

// The region's points that lie in the cell (they lie in the region already).
void LatticeBuilder::add_known_points(const std::vector<double>& known,
                                      std::vector<std::vector<double>>& points) const {
  const std::size_t p = static_cast<std::size_t>(p_);
  for (std::size_t k = 0; k + p <= known.size(); k += p) {
    bool inside = true;
    for (std::size_t r = 0; r < cell_.rhs.size() && inside; ++r) {
      double v = 0;
      for (std::size_t q = 0; q < p; ++q) v += cell_.rows[r * p + q] * known[k + q];
      inside = v <= cell_.rhs[r];
    }
    if (inside)
      points.emplace_back(known.begin() + static_cast<std::ptrdiff_t>(k),
                          known.begin() + static_cast<std::ptrdiff_t>(k + p));
  }
}

// The safeguard: every checked region's Chebyshev centre within the cell (when deeper than the
// band: nearer its facets the tree itself does not tell neighbours apart) and the order LPs'
// vertices.
void LatticeBuilder::check() {
  const int n = static_cast<int>(cell_.regions.size());
  std::vector<double> s(static_cast<std::size_t>(p_));
  for (int i = 0; i < n && out_.made; ++i) {
    const LatticeRegion& region = cell_.regions[static_cast<std::size_t>(i)];
    if (!region.check) continue;
    std::vector<std::vector<double>> points;
    std::vector<double> centre;
    ++out_.lp_calls;
    if (unit_chebyshev(region.poly, cell_.rows, cell_.rhs, p_, &centre) > opt_.band)
      points.push_back(centre);
    const std::vector<double>& v = vertices_[static_cast<std::size_t>(i)];
    for (std::size_t k = 0; k + p_ <= v.size(); k += static_cast<std::size_t>(p_)) {
      points.emplace_back(v.begin() + static_cast<std::ptrdiff_t>(k),
                          v.begin() + static_cast<std::ptrdiff_t>(k + p_));
      if (centre.empty()) continue;
      // region ∩ cell is convex: the midpoint of a vertex and the centre lies in it.
      std::vector<double> mid(centre);
      for (int q = 0; q < p_; ++q) mid[static_cast<std::size_t>(q)] += v[k + q];
      for (double& x : mid) x *= 0.5;
      points.push_back(std::move(mid));
    }
    if (region.points) add_known_points(*region.points, points);
    if (!overshoot_points(i, points)) out_.made = false;
    for (const std::vector<double>& point : points) {
      const double e = error_at(i, point);
      ++out_.points_checked;
      out_.worst_error = std::max(out_.worst_error, e);
      if (!(e <= opt_.check_tol)) out_.made = false;
    }
  }
}

LatticeResult LatticeBuilder::run() {
  for (const LatticeRegion& r : cell_.regions) bit_.emplace(r.law, 0);
  if (bit_.size() > static_cast<std::size_t>(kMaxLatticeLaws) || bit_.size() < 2) return out_;
  for (auto& [law, bit] : bit_) {
    bit = static_cast<int>(laws_.size());
    laws_.push_back(law);
    const ExplicitLaw& l = ctl_.laws[static_cast<std::size_t>(law)];
    unit_.push_back({l.K * half_.asDiagonal(), l.K * centre_ + l.k});
  }
  const std::size_t n = cell_.regions.size();
  empty_.assign(n, 0);
  vertices_.assign(n, {});
  const int nu = static_cast<int>(ctl_.laws[static_cast<std::size_t>(laws_[0])].k.size());
  // A region with nothing left inside the band has no term: its points lie within the band of
  // its neighbours, which the tree does not tell apart either.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(p_);
  for (std::size_t i = 0; i < n; ++i) {
    load(lp_, cell_.regions[i]);
    ++out_.lp_calls;
    empty_[i] = lp_.maximize(zero.data()).status == DenseLpStatus::infeasible;
  }
  const auto all_masks = [&] {
    out_.leaf.terms.clear();
    for (int j = 0; j < nu; ++j) out_.leaf.terms.push_back(masks(j));
  };
  const long before = std::count(empty_.begin(), empty_.end(), 1);
  all_masks();
  // An order LP found a region empty that the first test did not: its masks on the earlier
  // outputs are built again without it.
  if (std::count(empty_.begin(), empty_.end(), 1) != before) all_masks();
  for (const auto& t : out_.leaf.terms)
    if (t.empty()) return out_;
  compact();
  out_.made = true;
  check();
  return out_;
}

}  // namespace

LatticeResult build_lattice(const ExplicitController& controller, const LatticeCell& cell,
                            const LatticeOptions& options) {
  LatticeBuilder builder(controller, cell, options);
  return builder.run();
}

double unit_chebyshev(const UnitPolytope& poly, const std::vector<double>& extra_rows,
                      const std::vector<double>& extra_rhs, int p, std::vector<double>* centre) {
  // Variables (s, r): each row a's + r <= b (|a| = 1), the box as s_q +- r <= 1; maximize r.
  thread_local DenseLp lp;
  std::vector<double> lo(static_cast<std::size_t>(p) + 1, -1.0), hi(lo.size(), 1.0);
  lo[static_cast<std::size_t>(p)] = 0.0;
  lp.reset(p + 1, lo.data(), hi.data());
  std::vector<double> row(static_cast<std::size_t>(p) + 1, 1.0);
  const auto add = [&](const double* a, double b) {
    std::copy(a, a + p, row.begin());
    lp.add_row(row.data(), b);
  };
  for (int r = 0; r < poly.m; ++r) add(poly.rows + static_cast<std::size_t>(r) * p, poly.rhs[r]);
  for (std::size_t r = 0; r < extra_rhs.size(); ++r)
    add(&extra_rows[r * static_cast<std::size_t>(p)], extra_rhs[r]);
  std::vector<double> unit(static_cast<std::size_t>(p), 0.0);
  for (int q = 0; q < p; ++q)
    for (double sign : {1.0, -1.0}) {
      unit[static_cast<std::size_t>(q)] = sign;
      add(unit.data(), 1.0);
      unit[static_cast<std::size_t>(q)] = 0.0;
    }
  std::vector<double> objective(static_cast<std::size_t>(p) + 1, 0.0);
  objective[static_cast<std::size_t>(p)] = 1.0;
  const auto res = lp.maximize(objective.data());
  if (res.status != DenseLpStatus::optimal) return -1.0;
  if (centre) centre->assign(lp.x().begin(), lp.x().begin() + p);
  return res.value;
}

}  // namespace empc::expl
