#include "mpqp/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <random>
#include <unordered_map>
#include <unordered_set>

#include "common/parallel.hpp"
#include "mpqp/active_set.hpp"
#include "mpqp/build_cache.hpp"
#include "mpqp/critical_region.hpp"
#include "mpqp/duplicate_rows.hpp"
#include "mpqp/exact_region.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/polytope.hpp"
#include "mpqp/qp_primal.hpp"
#include "mpqp/redundancy_tolerance.hpp"
#include "mpqp/subset_screen.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {
namespace {

// The sets built while exploring one region, by active set (in front of the solve's shared
// cache, build_cache.hpp, without its locks). Building is a large share of the
// solver's time (docs/mpqp_degeneracy.md), and the same sets come back: the QP's answers at each
// shrinking step across a facet and across several facets, and every neighbour guess built for
// its facet test is needed again when its own turn comes.
using BuildCache = std::unordered_map<std::vector<int>, BuiltPtr, ActiveSetHash>;

// One explored active set: its region (unit-box coordinates) when full-dimensional, and the
// active sets found across its facets (with the builder's answer when one was computed here,
// handed on so that the neighbour's exploration does not build it again).
struct Explored {
  enum Kind { Full, Singular, Thin } kind = Singular;
  Region region;  // in unit-box coordinates; Ath/bth are the irredundant rows
  std::vector<std::vector<int>> neighbours;
  std::vector<BuiltPtr> neighbour_built;  // per neighbour; null when not built here
  long lps = 0, exact_lps = 0, qp_steps = 0;
};

class Explorer {
 public:
  Explorer(const ScaledProblem& S, const SolverOptions& opt)
      : S_(S), builder_(S.P), qp_(S.P.H, S.P.A), opt_(opt), unit_cols_(S.P.n(), S.P.m()) {
    for (int i = 0; i < S.P.m(); ++i) {
      const double w = S.P.A.row(i).norm();
      unit_cols_.col(i) =
          w > 0 ? Eigen::VectorXd(S.P.A.row(i).transpose() / w) : Eigen::VectorXd::Zero(S.P.n());
    }
  }

  // The builder's answer for `active`, from `cache` when it was built before.
  BuiltPtr built(const std::vector<int>& active, BuildCache& cache) const {
    auto it = cache.find(active);
    if (it != cache.end()) return it->second;
    BuiltPtr b = shared_.find(active);
    if (!b) {
      auto fresh = std::make_shared<Built>();
      fresh->ok = builder_.build(active, fresh->rows);
      b = std::move(fresh);
      shared_.insert(active, b);
    }
    return cache.emplace(active, std::move(b)).first->second;
  }

  // True when `active` is the optimal active set at s (its KKT conditions hold there).
  bool optimal_at(const std::vector<int>& active, const Eigen::VectorXd& s,
                  BuildCache& cache) const {
    const BuiltPtr b = built(active, cache);
    if (!b->ok) return false;
    const RegionRows& r = b->rows;
    return r.A.rows() == 0 || (r.A * s - r.b).maxCoeff() <= tol::kContains;
  }

  // The QP's optimal active sets at s: its working set and the strictly active part of it, and,
  // when neither is the optimal set as the builder defines it (degenerate points, where the
  // lexicographic rule picks one independent subset of the tight rows), the first subset of the
  // tight rows holding the strictly active ones that is.
  std::vector<std::vector<int>> qp_active_sets(const Eigen::VectorXd& s, BuildCache& cache) const {
    const Problem& P = S_.P;
    const QpResult res = qp_.solve(P.f + P.F * s, P.b + P.B * s);
    if (res.status != QpStatus::Optimal) return {};
    std::vector<int> strong;
    const double scale = tol::kStrongMultiplier * (1.0 + res.lambda.cwiseAbs().maxCoeff());
    for (int i : res.active)
      if (res.lambda(i) > scale) strong.push_back(i);
    std::vector<std::vector<int>> out{res.active};
    if (strong != res.active) out.push_back(strong);
    for (const auto& c : out)
      if (optimal_at(c, s, cache)) return out;
    std::vector<int> tight;  // at the solution
    const Eigen::VectorXd slack = P.b + P.B * s - P.A * res.z;
    for (int i = 0; i < P.m(); ++i) {
      const double w = P.A.row(i).norm();
      if (w > 0 && std::abs(slack(i)) <= tol::kTightSlack * w) tight.push_back(i);
    }
    // First the subsets holding the QP's strictly active rows, then any subset: where the tight
    // rows are dependent the multipliers are not unique, and the QP's need not be the
    // lexicographic set's.
    const Eigen::VectorXd r = -(P.H * res.z + P.f + P.F * s);  // = A_S' lambda_S at the optimum
    bool searched = false;
    if (auto c = tight_subset(strong, tight, s, r, cache, nullptr, &searched); !c.empty()) {
      out.insert(out.begin(), std::move(c));
      return out;
    }
    // The second search meets again every strict superset of `strong` that the first one tried
    // (same set, same test, same failure): those are skipped when the first ran to its end.
    if (auto c = tight_subset({}, tight, s, r, cache, searched ? &strong : nullptr, nullptr);
        !c.empty())
      out.insert(out.begin(), std::move(c));
    return out;
  }

  // The first set `base` + a subset of the other `tight` rows (by size, smallest first) that is
  // optimal at s; empty when none is (or the search would be too large).
  // r = -(H z + g) at the optimum: a set can only be optimal when r is a non-negative
  // combination of its rows, which a small least-squares solve tests before the region is built.
  // `known_failed`: sets strictly holding these rows are known to fail (they are still counted
  // towards the search's limit, so the search ends where it would have). `complete` (when given)
  // says whether every candidate was tried.
  std::vector<int> tight_subset(const std::vector<int>& base, const std::vector<int>& tight,
                                const Eigen::VectorXd& s, const Eigen::VectorXd& r,
                                BuildCache& cache, const std::vector<int>* known_failed,
                                bool* complete) const {
    const Problem& P = S_.P;
    if (complete) *complete = false;
    const double sign_tol = tol::kSubsetResidual * (1.0 + r.norm());
    std::vector<int> loose;
    for (int i : tight)
      if (!std::binary_search(base.begin(), base.end(), i)) loose.push_back(i);
    const int free = S_.P.n() - static_cast<int>(base.size());
    if (loose.size() > tol::kMaxLooseTight || free <= 0) return {};
    long tried = 0;
    // The search tries up to tol::kMaxSubsetCandidates sets per call, once the solver's largest
    // cost on the tracking MPC: the screen decides most of them without a QR
    // (subset_screen.hpp), and the QR's work arrays are kept across the candidates of one size.
    std::vector<int> c, order;  // the candidate ascending, and in the screen's order
    Eigen::MatrixXd At;
    Eigen::VectorXd lam;
    SubsetScreen screen(unit_cols_, r, sign_tol);
    for (int size = 1; size <= std::min<int>(free, static_cast<int>(loose.size())); ++size) {
      std::vector<char> pick(loose.size(), 0);
      std::fill(pick.begin(), pick.begin() + size, 1);
      const int cols = static_cast<int>(base.size()) + size;
      At.resize(P.n(), cols);
      Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(P.n(), cols);
      do {
        if (++tried > tol::kMaxSubsetCandidates) return {};
        order.assign(base.begin(), base.end());
        for (std::size_t j = 0; j < loose.size(); ++j)
          if (pick[j]) order.push_back(loose[j]);
        c = order;
        std::sort(c.begin(), c.end());
        if (known_failed && c.size() > known_failed->size() &&
            std::includes(c.begin(), c.end(), known_failed->begin(), known_failed->end()))
          continue;
        const SubsetScreen::Verdict v = screen.test(order);
        if (v == SubsetScreen::Verdict::Reject) continue;
        if (v == SubsetScreen::Verdict::Unsure && !qr_test(c, r, sign_tol, At, qr, lam)) continue;
        if (optimal_at(c, s, cache)) return c;
      } while (std::prev_permutation(pick.begin(), pick.end()));
    }
    if (complete) *complete = true;
    return {};
  }

  // The search's test of candidate c (ascending) by a column-pivoted QR of its unit rows: they
  // are independent and r = A_c' lam with lam >= 0, by least squares within sign_tol. At, qr
  // and lam are work arrays (At and qr sized for c).
  bool qr_test(const std::vector<int>& c, const Eigen::VectorXd& r, double sign_tol,
               Eigen::MatrixXd& At, Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr,
               Eigen::VectorXd& lam) const {
    for (std::size_t j = 0; j < c.size(); ++j)
      At.col(static_cast<Eigen::Index>(j)) = unit_cols_.col(c[j]);
    qr.compute(At);
    if (qr.rank() < static_cast<Eigen::Index>(c.size())) return false;
    lam = qr.solve(r);
    return !((At * lam - r).norm() > sign_tol || lam.minCoeff() < -sign_tol);
  }

  // `prebuilt`: the builder's answer for `active` when an earlier exploration computed it.
  Explored explore(const std::vector<int>& active, const BuiltPtr& prebuilt) const {
    Explored out;
    BuildCache cache;
    const BuiltPtr self = prebuilt ? prebuilt : built(active, cache);
    if (!self->ok) return out;
    const RegionRows* rows = &self->rows;
    const int p = builder_.p();
    Ball ball = chebyshev_ball(rows->A, rows->b, Eigen::VectorXd::Zero(p), 10.0);
    RegionRows exact_rows;
    if (ball.radius >= opt_.min_radius && ball.radius < tol::kExactSliver) {
      if (!exact_sliver(active, ball, exact_rows)) ball.radius = 0.0;  // none in exact arithmetic
      rows = &exact_rows;
    }
    if (!(ball.radius >= opt_.min_radius)) {
      out.kind = Explored::Thin;
      return out;
    }
    const RegionRows& rr = *rows;
    out.kind = Explored::Full;
    std::vector<char> is_box(rr.tags.size());
    for (std::size_t i = 0; i < rr.tags.size(); ++i) is_box[i] = builder_.is_box_tag(rr.tags[i]);
    const double tol = redundancy_tolerance(rr.K);
    const Irredundant irr =
        irredundant_rows(rr.A, rr.b, is_box, ball.center, opt_.seed ^ ActiveSetHash{}(active), tol);
    out.lps = irr.lps;
    out.exact_lps = irr.exact_lps;
    const int nk = static_cast<int>(irr.rows.size());
    Region& R = out.region;
    R.Ath.resize(nk, p);
    R.bth.resize(nk);
    for (int r = 0; r < nk; ++r) {
      R.Ath.row(r) = rr.A.row(irr.rows[r]);
      R.bth(r) = rr.b(irr.rows[r]);
    }
    R.K = rr.K;
    R.k = rr.k;
    R.active = active;
    R.center = ball.center;
    R.radius = ball.radius;
    const int m = builder_.m();
    for (int r = 0; r < nk; ++r) {
      const int f = irr.rows[r];
      const int tag = rr.tags[f];
      if (builder_.is_box_tag(tag)) continue;
      const Ball fb = facet_ball(rr.A, rr.b, irr.rows, f, irr.witness[r]);
      const Eigen::VectorXd fc = fb.radius > 0 ? fb.center : irr.witness[r];
      const double delta =
          std::clamp(tol::kFacetStepFraction * fb.radius, tol::kFacetStepMin, tol::kFacetStepMax);
      const Eigen::VectorXd s1 = fc + delta * rr.A.row(f).transpose();
      if (s1.cwiseAbs().maxCoeff() > 1.0) continue;  // the facet lies on the box
      std::vector<int> guess = active;
      if (tag < m) {
        guess.insert(std::upper_bound(guess.begin(), guess.end(), tag), tag);
      } else {
        guess.erase(std::find(guess.begin(), guess.end(), tag - m));
      }
      if (optimal_at(guess, s1, cache)) {
        out.neighbours.push_back(std::move(guess));
        continue;
      }
      // The guess may still be the neighbour, as a region thinner than delta (near-LICQ
      // violations give slivers of width ~1e-6 with steep laws): its own exploration decides.
      out.neighbours.push_back(std::move(guess));
      step_across(rr.A.row(f).transpose(), fc, delta, out, cache);
    }
    // Hand on the answers for the neighbours (the caller keeps those of sets not seen before).
    out.neighbour_built.reserve(out.neighbours.size());
    for (const auto& c : out.neighbours) {
      auto it = cache.find(c);
      out.neighbour_built.push_back(it != cache.end() ? it->second : nullptr);
    }
    return out;
  }

  // A sliver the float rows keep (radius in [min_radius, tol::kExactSliver)), decided and built
  // again in exact arithmetic (exact_region.hpp): true when it has a region of radius above
  // min_radius, then `rows` holds its rows and law rounded from the exact ones and `ball` their
  // Chebyshev ball. Nearly dependent active rows make the float law and facets of such a sliver
  // wrong by more than the check allows (docs/mpqp_degeneracy.md, "Slivers rebuilt exactly").
  bool exact_sliver(const std::vector<int>& active, Ball& ball, RegionRows& rows) const {
    const ExactRegion x = exact_region(S_.P, active, &rows);
    if (x.verdict != ExactRegionVerdict::Interior || !(x.radius_upper >= opt_.min_radius) ||
        rows.A.rows() == 0)
      return false;
    const Ball b = chebyshev_ball(rows.A, rows.b, Eigen::VectorXd::Zero(builder_.p()), 10.0);
    if (!(b.radius >= opt_.min_radius)) return false;
    ball = b;
    return true;
  }

  // Across the facet of normal a at its point fc: the QP's optimal active sets at fc + delta a,
  // and again at smaller steps while the region found there does not reach back to fc (something
  // thinner than the step lies in between, which would otherwise be jumped over).
  void step_across(const Eigen::VectorXd& a, const Eigen::VectorXd& fc, double delta, Explored& out,
                   BuildCache& cache) const {
    for (double d = delta; d >= tol::kMinStep; d *= 0.1) {
      const Eigen::VectorXd s1 = fc + d * a;
      ++out.qp_steps;
      const auto sets = qp_active_sets(s1, cache);  // empty: infeasible across, the set's edge
      bool found = false, reaches = sets.empty();
      for (const auto& c : sets) {
        const BuiltPtr b = built(c, cache);
        if (!b->ok) continue;
        const RegionRows& r = b->rows;
        if (r.A.rows() > 0 && (r.A * s1 - r.b).maxCoeff() > tol::kContains) continue;
        out.neighbours.push_back(c);
        found = true;
        if (r.A.rows() == 0 || (r.A * fc - r.b).maxCoeff() <= tol::kReach) reaches = true;
        break;
      }
      if (!found)
        for (const auto& c : sets) out.neighbours.push_back(c);
      if (reaches || !found) return;
    }
  }

  // Start points: the box centre, the most interior feasible parameter, random points.
  std::vector<std::vector<int>> seeds() const {
    const int p = builder_.p();
    std::vector<Eigen::VectorXd> pts{Eigen::VectorXd::Zero(p)};
    std::mt19937_64 rng(opt_.seed);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (int i = 0; i < 16; ++i) {
      Eigen::VectorXd s(p);
      for (int q = 0; q < p; ++q) s(q) = uni(rng);
      pts.push_back(s);
    }
    const Eigen::VectorXd deep = deepest_feasible_parameter();
    if (deep.size() == p) pts.push_back(deep);
    std::vector<std::vector<int>> out;
    BuildCache cache;
    for (const auto& s : pts)
      for (auto& c : qp_active_sets(s, cache)) out.push_back(std::move(c));
    return out;
  }

 private:
  // max t s.t. A z - B s + t |[A_i, -B_i]| <= b, |s_q| + t <= 1: an interior point of the feasible
  // parameter set (empty vector when there is none).
  Eigen::VectorXd deepest_feasible_parameter() const {
    const Problem& P = S_.P;
    const int n = P.n(), m = P.m(), p = P.p();
    Eigen::MatrixXd A(m + 2 * p + 1, n + p + 1);
    Eigen::VectorXd b(m + 2 * p + 1);
    A.setZero();
    for (int i = 0; i < m; ++i) {
      A.row(i).head(n) = P.A.row(i);
      A.row(i).segment(n, p) = -P.B.row(i);
      const double nrm = A.row(i).head(n + p).norm();
      if (nrm < tol::kZeroRowNorm) {
        A.row(i).setZero();
        A(i, n + p) = 0;
        b(i) = std::max(P.b(i), 0.0);
        continue;
      }
      A.row(i).head(n + p) /= nrm;
      A(i, n + p) = 1.0;
      b(i) = P.b(i) / nrm;
    }
    for (int q = 0; q < p; ++q) {
      A(m + 2 * q, n + q) = 1.0;
      A(m + 2 * q, n + p) = 1.0;
      b(m + 2 * q) = 1.0;
      A(m + 2 * q + 1, n + q) = -1.0;
      A(m + 2 * q + 1, n + p) = 1.0;
      b(m + 2 * q + 1) = 1.0;
    }
    A(m + 2 * p, n + p) = 1.0;
    b(m + 2 * p) = 1.0;
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(n + p + 1);
    x0(n + p) = std::min(1.0, (b - A * x0).minCoeff());
    Eigen::VectorXd c = Eigen::VectorXd::Zero(n + p + 1);
    c(n + p) = -1.0;
    const LpResult lp = solve_lp(c, A, b, x0);
    if (lp.status != LpStatus::Optimal || lp.x(n + p) <= 0) return {};
    return lp.x.segment(n, p);
  }

  const ScaledProblem& S_;
  RegionBuilder builder_;
  PrimalQp qp_;
  const SolverOptions& opt_;
  Eigen::MatrixXd unit_cols_;        // column i: the unit row i of A (zero for a zero row)
  mutable SharedBuildCache shared_;  // every exploration's builds
};

// Back from unit-box coordinates s to theta = c + D s, with the value function and the Chebyshev
// ball in theta coordinates.
void to_theta(const Problem& P, const ScaledProblem& S, Region& R) {
  const Eigen::VectorXd Dinv = S.halfwidth.cwiseInverse();
  Eigen::MatrixXd A = R.Ath * Dinv.asDiagonal();
  Eigen::VectorXd b = R.bth + A * S.center;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double nrm = A.row(i).norm();
    A.row(i) /= nrm;
    b(i) /= nrm;
  }
  R.Ath = A;
  R.bth = b;
  R.K = R.K * Dinv.asDiagonal();
  R.k = R.k - R.K * S.center;
  R.Vq = R.K.transpose() * P.H * R.K + P.F.transpose() * R.K + R.K.transpose() * P.F;
  R.Vq = 0.5 * (R.Vq + R.Vq.transpose());
  R.vl = R.K.transpose() * (P.H * R.k + P.f) + P.F.transpose() * R.k;
  R.vc = 0.5 * R.k.dot(P.H * R.k) + P.f.dot(R.k);
  const Eigen::VectorXd hint = S.center + S.halfwidth.cwiseProduct(R.center);
  const Ball ball = chebyshev_ball(R.Ath, R.bth, hint, 10.0 * S.halfwidth.maxCoeff());
  R.center = ball.center;
  R.radius = ball.radius;
}

}  // namespace

Partition solve_mpqp(const Problem& P, const SolverOptions& opt, SolverStats* stats_out) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // Duplicate rows (positive multiples of an earlier row) go first: each region then has one
  // active set, in the indices of the first row of each group.
  std::vector<int> kept;
  const Problem Pu = without_duplicate_rows(P, kept);
  const ScaledProblem S = scale_to_unit_box(Pu);
  const Explorer ex(S, opt);
  SolverStats st;
  Partition part;
  part.name = P.name;
  part.theta_lb = P.theta_lb;
  part.theta_ub = P.theta_ub;

  std::unordered_set<std::vector<int>, ActiveSetHash> seen;
  // The frontier, with the builder's answer for each set when its discoverer computed it (held
  // only while the set waits: the frontier is a small part of the sets explored).
  struct Pending {
    std::vector<int> active;
    BuiltPtr built;
  };
  std::deque<Pending> queue;
  for (auto& c : ex.seeds())
    if (seen.insert(c).second) queue.push_back({std::move(c), nullptr});
  const unsigned threads = opt.threads ? opt.threads : default_threads();
  while (!queue.empty()) {
    if ((opt.time_limit > 0 && elapsed() > opt.time_limit) ||
        (opt.max_regions > 0 && static_cast<long>(part.regions.size()) >= opt.max_regions)) {
      st.complete = false;
      break;
    }
    const std::size_t nb = std::min<std::size_t>(queue.size(), 64 * threads);
    std::vector<Pending> batch(std::make_move_iterator(queue.begin()),
                               std::make_move_iterator(queue.begin() + nb));
    queue.erase(queue.begin(), queue.begin() + nb);
    std::vector<Explored> done(nb);
    parallel_for(
        nb,
        [&](std::size_t i) {
          done[i] = ex.explore(batch[i].active, batch[i].built);
          batch[i].built.reset();
        },
        threads);
    for (auto& e : done) {
      ++st.candidates;
      st.lps += e.lps;
      st.exact_lps += e.exact_lps;
      st.qp_steps += e.qp_steps;
      if (e.kind == Explored::Singular) ++st.licq_failures;
      if (e.kind == Explored::Thin) ++st.lower_dimensional;
      for (std::size_t j = 0; j < e.neighbours.size(); ++j)
        if (seen.insert(e.neighbours[j]).second)
          queue.push_back({std::move(e.neighbours[j]), std::move(e.neighbour_built[j])});
      e.neighbour_built.clear();
      if (e.kind == Explored::Full) part.regions.push_back(std::move(e.region));
    }
    if (opt.on_progress)
      opt.on_progress(static_cast<long>(part.regions.size()), static_cast<long>(queue.size()),
                      elapsed());
  }
  parallel_for(
      part.regions.size(),
      [&](std::size_t i) {
        to_theta(P, S, part.regions[i]);
        for (int& a : part.regions[i].active) a = kept[a];
      },
      threads);
  st.seconds = elapsed();
  if (stats_out) *stats_out = st;
  return part;
}

}  // namespace empc::mpqp
