#include "mpqp/check.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>

#include "common/parallel.hpp"
#include "mpqp/exact_lp.hpp"
#include "mpqp/exact_qp.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/overlap_proof.hpp"
#include "mpqp/polytope.hpp"
#include "mpqp/qp_primal.hpp"
#include "mpqp/region_locator.hpp"

namespace empc::mpqp {

namespace {

// The largest misfit between two regions' copies of a shared facet (unit-box units) that the
// continuity check takes as rounding: the solver's own redundancy tolerance for steep laws goes
// down to 1e-13, and a misfit beyond 1e-10 is a gap or an overlap, not rounding.
constexpr double kMaxMisfit = 1e-10;
// The overlap test's margin (unit-box coordinates): two regions overlap when their intersection
// holds a ball of radius above it. Far above the LPs' rounding (1e-11) and far below the regions
// the solver keeps on purpose (a Chebyshev radius of 1e-7 is where it rebuilds slivers exactly).
constexpr double kOverlapMargin = 1e-7;
// Rows whose normals make a cosine below -kOppositeCos are tried as a shared facet (a pair of
// near-opposite rows, as between neighbours): the slab test below is exact for any pair, this
// only skips pairs that cannot give a thin slab.
constexpr double kOppositeCos = 0.999;
// Steps across a facet (unit-box coordinates): from kFirstStep down by tenfold to kLastStep, the
// solver's own smallest step, so that a region the solver reached across the facet is found.
constexpr double kFirstStep = 1e-6, kLastStep = 1e-9;
// A neighbour found across a facet that misses the facet point by more than this is replaced by
// the region of the index that meets the point most closely (the rounding of a shared facet
// between two H-representations is 1e-13 for laws of |K| ~ 1e7 in the unit box).
constexpr double kNeighbourReach = 1e-13;
// A law difference at a facet counts as a jump above this many optimality tolerances: both laws
// are within tol of the QP on their own sides, and the facet point is evaluated by both.
constexpr double kJumpTolerances = 10.0;
// Radius cap of the Chebyshev LPs: regions live in the unit box, whose inradius is 1.
constexpr double kRadiusCap = 10.0;
// Samples per parallel work item, and the discontinuities the report details at most.
constexpr long kSampleChunk = 500;
constexpr std::size_t kMaxDetails = 20;
// An extent that an LP could not bound.
constexpr double kUnbounded = 1e300;

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// The reference QP of the checks.
using ReferenceQp = PrimalQp;

double rel_error(const Eigen::VectorXd& z, const Eigen::VectorXd& ref) {
  return (z - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
}

struct Reference {
  const Problem& P;
  ReferenceQp qp;
  explicit Reference(const Problem& pb) : P(pb), qp(pb.H, pb.A) {}
  QpResult solve(const Eigen::VectorXd& th) const {
    return qp.solve(P.f + P.F * th, P.b + P.B * th);
  }
  // The error of z at th against the QP solution `qp` (status Optimal or not), with CGAL's exact
  // QP as the second opinion wherever the float one says more than `tol` or is not Optimal: on
  // two near-parallel active rows (relative difference 1e-6, random air-path problems) the float
  // QP is off by up to 1.6e-6 where the law is right to 1e-9. `exact` counts the second opinions;
  // a negative error: infeasible by both.
  double error(const Eigen::VectorXd& z, const Eigen::VectorXd& th, const QpResult& qp, double tol,
               long& exact) const {
    const double e = qp.status == QpStatus::Optimal ? rel_error(z, qp.z) : -1.0;
    if (e >= 0 && e <= tol) return e;
    ++exact;
    const ExactQpResult x = solve_qp_exact_at(P.H, P.f, P.F, P.A, P.b, P.B, th);
    return x.status == QpStatus::Optimal ? rel_error(z, x.z) : -1.0;
  }
};

// Phase times: printed to stderr as progress (when asked) and kept in the report.
class Phases {
 public:
  Phases(CheckReport& rep, bool print) : rep_(rep), print_(print), t_(Clock::now()) {}
  void done(const std::string& name, const std::string& detail = "") {
    const auto now = Clock::now();
    const double sec = std::chrono::duration<double>(now - t_).count();
    t_ = now;
    rep_.phase_seconds.emplace_back(name, sec);
    if (print_) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2f s", sec);
      std::cerr << "mpqp check: " << name << " " << buf << (detail.empty() ? "" : ", ") << detail
                << std::endl;
    }
  }

 private:
  using Clock = std::chrono::steady_clock;
  CheckReport& rep_;
  bool print_;
  Clock::time_point t_;
};

// Whether one row a'x <= b of region i leaves less than `margin` of a box holding the intersection
// of regions i and j (the intersection of their boxes) on its side: then i and j meet at most in a
// slab of width `margin`, whose Chebyshev radius is <= margin / 2.
bool separated_by_row(const ScaledRegions& S, int i, const Eigen::VectorXd& lo,
                      const Eigen::VectorXd& hi, double margin) {
  const Eigen::MatrixXd& A = S.A[i];
  const Eigen::VectorXd& b = S.b[i];
  for (Eigen::Index k = 0; k < A.rows(); ++k) {
    double m = 0.0;  // min of a'x over the box
    for (Eigen::Index q = 0; q < A.cols(); ++q) m += A(k, q) * (A(k, q) > 0 ? lo(q) : hi(q));
    if (m >= b(k) - margin) return true;
  }
  return false;
}

Eigen::VectorXd law(const Region& r, const Eigen::VectorXd& th) {
  return r.K * th + r.k;
}

// Whether a jump between the laws of r and nb at the facet point xf (unit-box coordinates, the
// facet's outward unit normal a) lies in a slab of width 2 w around the facet: each law is exact
// (CGAL's QP, within tol) at w on its own side. On random air-path problems with hard state
// limits, four nearly dependent active rows give slivers of Chebyshev radius ~3e-13 and law
// slope ~7.5e7 between regions whose facets meet to 3e-13: the solver drops them (below its
// min_radius), and the laws on either side, exact there, differ by 2e-7..1e-5 at the facet.
bool sliver_explains(const Reference& ref, const ScaledRegions& S, const Region& r,
                     const Region& nb, const Eigen::VectorXd& xf, const Eigen::VectorXd& a,
                     double w, double tol) {
  long exact = 0;
  const QpResult none;  // status NumericalError: CGAL decides
  for (const int side : {-1, 1}) {
    const Eigen::VectorXd th = S.to_theta(xf + side * w * a);
    const double e = ref.error(law(side < 0 ? r : nb, th), th, none, tol, exact);
    if (e < 0 || e > tol) return false;
  }
  return true;
}

// Directions along which the regions' extents separate more pairs than along the axes: the
// principal axes of the regions' centres (the shape of the feasible set) and of their facet
// normals (the directions the regions are thin in). Unit vectors, as columns.
Eigen::MatrixXd separating_directions(const ScaledRegions& S,
                                      const std::vector<Eigen::VectorXd>& x0) {
  const Eigen::Index p = S.c.size();
  Eigen::MatrixXd U(p, 0);
  if (x0.size() < 2) return U;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(p);
  for (const auto& x : x0) mean += x;
  mean /= static_cast<double>(x0.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(p, p), N = Eigen::MatrixXd::Zero(p, p);
  for (const auto& x : x0) C += (x - mean) * (x - mean).transpose();
  for (const auto& A : S.A) N += A.transpose() * A;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ec(C), en(N);
  U.resize(p, 2 * p);
  U << ec.eigenvectors(), en.eigenvectors();
  return U;
}

// The interval of u'x over each region, for each column u of U (by LP from the centre); where an
// LP fails, the interval is unbounded on that side.
void region_extent(const ScaledRegions& S, const Eigen::VectorXd& x0, const Eigen::MatrixXd& U,
                   std::size_t r, Eigen::VectorXd& lo, Eigen::VectorXd& hi) {
  lo = Eigen::VectorXd::Constant(U.cols(), -kUnbounded);
  hi = Eigen::VectorXd::Constant(U.cols(), kUnbounded);
  for (Eigen::Index d = 0; d < U.cols(); ++d) {
    const Eigen::VectorXd u = U.col(d);
    const LpResult a = solve_lp(-u, S.A[r], S.b[r], x0);
    if (a.status == LpStatus::Optimal) hi(d) = u.dot(a.x);
    const LpResult b = solve_lp(u, S.A[r], S.b[r], x0);
    if (b.status == LpStatus::Optimal) lo(d) = u.dot(b.x);
  }
}

// Whether a row a'x <= b of region i and a nearly opposite row a_l'x <= b_l of region j (a shared
// facet, as between neighbours) leave only a slab thinner than `margin`: with e = a + a_l, on the
// intersection (inside the box) a'x >= min_box(e'x) - b_l, so a'x lies in an interval of width
// b + b_l - min_box(e'x).
bool separated_by_facet(const ScaledRegions& S, int i, int j, const Eigen::VectorXd& lo,
                        const Eigen::VectorXd& hi, double margin) {
  const Eigen::MatrixXd &Ai = S.A[i], &Aj = S.A[j];
  for (Eigen::Index k = 0; k < Ai.rows(); ++k)
    for (Eigen::Index l = 0; l < Aj.rows(); ++l) {
      if (Ai.row(k).dot(Aj.row(l)) > -kOppositeCos) continue;
      double m = 0.0;  // min of e'x over the box
      for (Eigen::Index q = 0; q < Ai.cols(); ++q) {
        const double e = Ai(k, q) + Aj(l, q);
        m += e * (e > 0 ? lo(q) : hi(q));
      }
      if (S.b[i](k) + S.b[j](l) - m <= margin) return true;
    }
  return false;
}

// The report's failures, from its figures.
void list_failures(const Partition& part, double tol, CheckReport& rep) {
  if (rep.uncovered > 0)
    rep.failures.push_back(std::to_string(rep.uncovered) + " feasible samples lie in no region");
  if (rep.covered_infeasible > 0)
    rep.failures.push_back(std::to_string(rep.covered_infeasible) +
                           " samples the QP calls infeasible lie in a region");
  if (rep.max_error > tol)
    rep.failures.push_back("the law differs from the QP solution by " +
                           std::to_string(rep.max_error) + " (relative) > tolerance");
  if (rep.bad_centers > 0)
    rep.failures.push_back(std::to_string(rep.bad_centers) +
                           " Chebyshev centres where the law is not the QP solution");
  if (rep.overlaps > 0)
    rep.failures.push_back(std::to_string(rep.overlaps) + " pairs of regions overlap");
  if (rep.discontinuities > 0)
    rep.failures.push_back(std::to_string(rep.discontinuities) +
                           " facets where the laws on the two sides differ");
  if (rep.facets_without_neighbour > 0)
    rep.failures.push_back(std::to_string(rep.facets_without_neighbour) +
                           " facets with no region across that meets them (an uncovered sliver)");
  if (part.regions.empty() && rep.infeasible < rep.samples)
    rep.failures.push_back("the partition has no regions");
}

// A facet of region r at which the continuity test compares laws: its point xf (unit-box
// coordinates) and outward normal a.
struct FacetPoint {
  int region, row;
  Eigen::VectorXd xf, a;
};

// Per-region figures of the continuity test, merged under the lock.
struct ContinuityTally {
  long tested = 0, jumps = 0, gaps = 0, slivers = 0;
  double worst = 0.0, unexplained = 0.0, sliver_jump = 0.0;
};

// The checks of one partition, one named step each (see check.hpp for what each one tests).
class Checker {
 public:
  Checker(const Partition& part, const Problem& P, const CheckOptions& opt)
      : part_(part),
        opt_(opt),
        ref_(P),
        S_(scale_regions(part)),
        threads_(opt.threads ? opt.threads : default_threads()),
        phase_(rep_, opt.progress),
        nr_(part.regions.size()),
        p_(P.p()) {
    rep_.regions = static_cast<long>(nr_);
    rep_.overlap_method = opt.overlap_method == OverlapMethod::Lp ? "lp" : "adjacency";
    // Bounding boxes of the regions (in s): for the overlap sweep, the continuity scan and the
    // spatial index of the searches.
    boxes_ = region_boxes(part, S_, threads_);
    loc_ = std::make_unique<Locator>(part, S_, &boxes_, opt.index);
    phase_.done("bounding boxes and index", std::to_string(nr_) + " regions");
  }

  CheckReport run() {
    check_samples();
    check_centres();
    if (opt_.overlaps && nr_ > 1) check_overlaps();
    if (opt_.continuity) check_continuity();
    list_failures(part_, opt_.tol, rep_);
    return std::move(rep_);
  }

 private:
  // The i-th sample in the unit box (a hash of seed and i: the same with any thread count).
  Eigen::VectorXd sample(long i) const {
    Eigen::VectorXd s(p_);
    std::uint64_t h = splitmix(opt_.seed * 0x100000001b3ull + static_cast<std::uint64_t>(i));
    for (int q = 0; q < p_; ++q) {
      h = splitmix(h);
      s(q) = -1.0 + 2.0 * (static_cast<double>(h >> 11) * 0x1.0p-53);
    }
    return s;
  }

  // Coverage and optimality at sample i, into `local`.
  void check_sample(long i, long chunks, CheckReport& local) const {
    const Eigen::VectorXd s = sample(i);
    const Eigen::VectorXd th = S_.to_theta(s);
    ++local.samples;
    const QpResult qp = ref_.solve(th);
    bool scan = false;
    if (qp.status != QpStatus::Optimal) {
      ++local.infeasible;
      if (local.infeasible_scanned < opt_.infeasible_scans / chunks + 1) {
        ++local.infeasible_scanned;
        // A point the QP calls infeasible must lie in no region (beyond the tolerance).
        if (loc_->locate(s, nullptr, scan) >= 0) ++local.covered_infeasible;
      }
      return;
    }
    const int r = loc_->locate(s, &qp, scan);
    if (scan) ++local.located_by_scan;
    if (r < 0) {
      ++local.uncovered;
      return;
    }
    local.max_error = std::max(local.max_error, ref_.error(law(part_.regions[r], th), th, qp,
                                                           opt_.tol, local.exact_second_opinions));
  }

  void check_samples() {
    const long chunks = (opt_.samples + kSampleChunk - 1) / kSampleChunk;
    parallel_for(
        static_cast<std::size_t>(chunks),
        [&](std::size_t ci) {
          CheckReport local;
          const long begin = static_cast<long>(ci) * kSampleChunk;
          for (long i = begin; i < std::min(opt_.samples, begin + kSampleChunk); ++i)
            check_sample(i, chunks, local);
          std::lock_guard<std::mutex> lock(mu_);
          rep_.samples += local.samples;
          rep_.infeasible += local.infeasible;
          rep_.infeasible_scanned += local.infeasible_scanned;
          rep_.covered_infeasible += local.covered_infeasible;
          rep_.uncovered += local.uncovered;
          rep_.located_by_scan += local.located_by_scan;
          rep_.exact_second_opinions += local.exact_second_opinions;
          rep_.max_error = std::max(rep_.max_error, local.max_error);
        },
        threads_);
    phase_.done("samples", std::to_string(rep_.samples) + " samples, " +
                               std::to_string(rep_.located_by_scan) + " located by search");
  }

  // Optimality at the Chebyshev centres.
  void check_centres() {
    parallel_for(
        nr_,
        [&](std::size_t r) {
          const Region& R = part_.regions[r];
          long exact = 0;
          const double e =
              ref_.error(law(R, R.center), R.center, ref_.solve(R.center), opt_.tol, exact);
          std::lock_guard<std::mutex> lock(mu_);
          rep_.exact_second_opinions += exact;
          if (e < 0) {
            ++rep_.bad_centers;
            return;
          }
          rep_.max_center_error = std::max(rep_.max_center_error, e);
          if (e > opt_.tol) ++rep_.bad_centers;
        },
        threads_);
    rep_.max_error = std::max(rep_.max_error, rep_.max_center_error);
    phase_.done("centres");
  }

  // Overlaps, by the proof (overlap_proof.hpp) with LPs on the pairs it leaves, or by LPs on
  // every candidate pair. When the pairs the proof leaves hold an overlap, every pair is tested,
  // so that the figures are those of the LP pass.
  void check_overlaps() {
    if (opt_.overlap_method == OverlapMethod::Lp) {
      overlap_sweep(nullptr);
      return;
    }
    x0_.resize(nr_);
    for (std::size_t r = 0; r < nr_; ++r) x0_[r] = S_.to_s(part_.regions[r].center);
    const OverlapProof proof = prove_no_overlap(S_, boxes_, x0_, threads_);
    rep_.overlap_proof = {{"complete", proof.complete},
                          {"reference_region", proof.reference},
                          {"far_facets", proof.far_facets},
                          {"unmatched_far_facets", proof.unmatched_far_facets},
                          {"no_opposite_row", proof.no_opposite},
                          {"not_held", proof.not_held},
                          {"unseparated", proof.unseparated},
                          {"unmatched_regions", proof.unmatched_regions},
                          {"containment_lps", proof.containment_lps}};
    phase_.done("overlap proof", std::to_string(proof.far_facets) + " far facets, " +
                                     std::to_string(proof.unmatched_far_facets) + " unmatched");
    overlap_sweep(&proof);
    if (rep_.overlaps > 0) {
      rep_.overlap_candidate_pairs = rep_.overlap_pairs_separated = rep_.overlap_pairs_tested = 0;
      rep_.overlaps = 0;
      rep_.overlap_details.clear();
      rep_.overlap_check_complete = true;
      rep_.overlap_proof["all_pairs_tested"] = true;
      proof_ = nullptr;
      overlap_sweep(nullptr);
    }
  }

  // A sweep over the first coordinate of the bounding boxes gives the candidate pairs; with
  // `proof`, just the pairs it leaves go on to the prefilter and the LP: a region owning an
  // unmatched far facet and one whose box meets those facets' box.
  void overlap_sweep(const OverlapProof* proof) {
    const std::vector<char>* only = proof ? &proof->unmatched : nullptr;
    proof_ = proof;
    std::vector<int> order(nr_);
    for (std::size_t r = 0; r < nr_; ++r) order[r] = static_cast<int>(r);
    const auto& lo = boxes_.lo;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return lo[a](0) < lo[b](0); });
    const bool lps = !only || std::any_of(only->begin(), only->end(), [](char c) { return c; });
    x0_.resize(nr_);
    for (std::size_t r = 0; r < nr_; ++r) x0_[r] = S_.to_s(part_.regions[r].center);
    U_ = opt_.overlap_prefilter && lps ? separating_directions(S_, x0_) : Eigen::MatrixXd(p_, 0);
    elo_.assign(nr_, Eigen::VectorXd());
    ehi_.assign(nr_, Eigen::VectorXd());
    extents_once_ = std::make_unique<std::once_flag[]>(nr_);
    if (!only) {  // every region's, at once (with `only`, those of the pairs tested, when needed)
      parallel_for(
          nr_, [&](std::size_t r) { extent(static_cast<int>(r)); }, threads_);
      phase_.done("extents", std::to_string(U_.cols()) + " directions");
    }
    std::atomic<long> lp_pairs{0};
    parallel_for(
        nr_, [&](std::size_t a) { sweep_from(order, a, lp_pairs); }, threads_);
    std::sort(rep_.overlap_details.begin(), rep_.overlap_details.end(),
              [](const nlohmann::json& a, const nlohmann::json& b) {
                return a["regions"] < b["regions"];
              });
    phase_.done("overlaps", std::to_string(rep_.overlap_candidate_pairs) + " candidate pairs, " +
                                std::to_string(rep_.overlap_pairs_separated) + " separated, " +
                                std::to_string(rep_.overlap_pairs_tested) + " LPs");
  }

  // Whether the boxes of i and j meet by more than the margin in every coordinate.
  bool boxes_meet(int i, int j) const {
    const auto &lo = boxes_.lo, &hi = boxes_.hi;
    for (int q = 1; q < p_; ++q)
      if (!(lo[j](q) < hi[i](q) - kOverlapMargin && lo[i](q) < hi[j](q) - kOverlapMargin))
        return false;
    return true;
  }

  // Whether i and j can meet at most in a slab thinner than the margin, whose Chebyshev radius is
  // <= margin / 2: extents along a direction u that overlap by at most the margin, or a row (or a
  // pair of opposite rows) over the intersection of the two boxes, which holds the regions'.
  bool prefilter_separates(int i, int j) const {
    extent(i);
    extent(j);
    for (Eigen::Index d = 0; d < U_.cols(); ++d)
      if (elo_[j](d) >= ehi_[i](d) - kOverlapMargin || elo_[i](d) >= ehi_[j](d) - kOverlapMargin)
        return true;
    if (!opt_.overlap_prefilter) return false;
    const Eigen::VectorXd blo = boxes_.lo[i].cwiseMax(boxes_.lo[j]);
    const Eigen::VectorXd bhi = boxes_.hi[i].cwiseMin(boxes_.hi[j]);
    return separated_by_row(S_, i, blo, bhi, kOverlapMargin) ||
           separated_by_row(S_, j, blo, bhi, kOverlapMargin) ||
           separated_by_facet(S_, i, j, blo, bhi, kOverlapMargin);
  }

  // Region r's extents along the prefilter's directions, computed once.
  void extent(int r) const {
    std::call_once(extents_once_[r], [&] { region_extent(S_, x0_[r], U_, r, elo_[r], ehi_[r]); });
  }

  // The LP's verdict: the intersection holds a ball of radius above the margin. An overlap is
  // recorded with what names it (both regions and the shared ball), so it can be analysed.
  bool overlap_lp(int i, int j) {
    Eigen::MatrixXd A(S_.A[i].rows() + S_.A[j].rows(), p_);
    Eigen::VectorXd bb(A.rows());
    A << S_.A[i], S_.A[j];
    bb << S_.b[i], S_.b[j];
    const Ball ball = chebyshev_ball(A, bb, x0_[i], kRadiusCap);
    // A ball the float LP could not hold (rows parallel to 1e-12 around a sliver) is decided
    // exactly on the doubles.
    const bool overlap = ball.held ? ball.radius > kOverlapMargin
                                   : exact_holds_ball_above(A, bb, kOverlapMargin, kRadiusCap);
    if (overlap) record_overlap(i, j, ball);
    return overlap;
  }

  void record_overlap(int i, int j, const Ball& ball) {
    const Region& a = part_.regions[std::min(i, j)];
    const Region& b = part_.regions[std::max(i, j)];
    const Eigen::VectorXd c = S_.to_theta(ball.center);
    std::lock_guard<std::mutex> lock(mu_);
    if (rep_.overlap_details.size() >= kMaxDetails) return;
    rep_.overlap_details.push_back({{"regions", {std::min(i, j), std::max(i, j)}},
                                    {"active", {a.active, b.active}},
                                    {"radius", {a.radius, b.radius}},
                                    {"shared_radius", ball.radius},
                                    {"theta", std::vector<double>(c.data(), c.data() + c.size())}});
  }

  // Whether the proof leaves the pair (i, j) to the LPs (see overlap_proof.hpp).
  bool left_by_proof(int i, int j) const {
    auto meets = [&](int u, int v) {
      return proof_->unmatched[u] &&
             (boxes_.lo[v].array() <= proof_->unmatched_hi[u].array()).all() &&
             (proof_->unmatched_lo[u].array() <= boxes_.hi[v].array()).all();
    };
    return meets(i, j) || meets(j, i);
  }

  // The pairs of the a-th region of the sweep order with the later ones whose boxes meet it.
  void sweep_from(const std::vector<int>& order, std::size_t a, std::atomic<long>& lp_pairs) {
    long candidates = 0, separated = 0, lps = 0, overlaps = 0;
    bool budget = false;
    const int i = order[a];
    for (std::size_t b = a + 1; b < nr_; ++b) {
      const int j = order[b];
      if (boxes_.lo[j](0) >= boxes_.hi[i](0) - kOverlapMargin) break;
      if (!boxes_meet(i, j)) continue;
      ++candidates;
      if (proof_ && !left_by_proof(i, j)) continue;
      if (prefilter_separates(i, j)) {
        ++separated;
        continue;
      }
      if (lp_pairs.fetch_add(1) >= opt_.max_overlap_pairs) {
        budget = true;  // the safety limit on LPs: the check is then incomplete
        break;
      }
      ++lps;
      if (overlap_lp(i, j)) ++overlaps;
    }
    std::lock_guard<std::mutex> lock(mu_);
    rep_.overlap_candidate_pairs += candidates;
    rep_.overlap_pairs_separated += separated;
    rep_.overlap_pairs_tested += lps;
    rep_.overlaps += overlaps;
    if (budget) rep_.overlap_check_complete = false;
  }

  // Continuity: each facet's Chebyshev centre, the region just across it, both laws there.
  void check_continuity() {
    parallel_for(
        nr_, [&](std::size_t r) { continuity_of(static_cast<int>(r)); }, threads_);
    std::sort(rep_.discontinuity_details.begin(), rep_.discontinuity_details.end(),
              [](const nlohmann::json& a, const nlohmann::json& b) {
                return std::make_pair(a["region"].get<long>(), a["facet_row"].get<long>()) <
                       std::make_pair(b["region"].get<long>(), b["facet_row"].get<long>());
              });
    phase_.done("continuity", std::to_string(rep_.facets_tested) + " facets");
  }

  void continuity_of(int r) {
    const Eigen::MatrixXd& A = S_.A[r];
    const Eigen::VectorXd& b = S_.b[r];
    const Eigen::VectorXd x0 = S_.to_s(part_.regions[r].center);
    std::vector<int> rows(static_cast<std::size_t>(A.rows()));
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
    ContinuityTally t;
    for (int f = 0; f < A.rows(); ++f) {
      const LpResult on = solve_lp(-A.row(f).transpose(), A, b, x0);
      if (on.status != LpStatus::Optimal) continue;
      const Ball fb = facet_ball(A, b, rows, f, on.x);
      FacetPoint fp{r, f, fb.radius > 0 ? fb.center : on.x, A.row(f).transpose()};
      if ((fp.xf + kFirstStep * fp.a).cwiseAbs().maxCoeff() > 1.0) continue;  // a box facet
      bool feasible = true;
      int nb = neighbour_across(fp, feasible);
      if (!feasible) continue;
      if (nb < 0) {
        ++t.gaps;  // no region across reaches this facet: a sliver of the box is uncovered
        continue;
      }
      double v = 0.0;
      nb = closest_neighbour(fp, nb, v);
      compare_laws(fp, nb, v, t);
    }
    std::lock_guard<std::mutex> lock(mu_);
    rep_.facets_tested += t.tested;
    rep_.discontinuities += t.jumps;
    rep_.facets_without_neighbour += t.gaps;
    rep_.max_jump = std::max(rep_.max_jump, t.worst);
    rep_.max_unexplained_jump = std::max(rep_.max_unexplained_jump, t.unexplained);
    rep_.jumps_across_slivers += t.slivers;
    rep_.max_sliver_jump = std::max(rep_.max_sliver_jump, t.sliver_jump);
  }

  // Steps across at shrinking distances until the region found there holds the facet point
  // itself: a region thinner than the step (a steep law in a sliver) may lie in between, and laws
  // of regions that do not meet are not comparable. Both laws are then evaluated at the facet
  // point, which both regions hold. -1: none; `feasible` false: the feasible set ends here.
  int neighbour_across(const FacetPoint& fp, bool& feasible) const {
    int nb = -1;
    for (double d = kFirstStep; d >= kLastStep && nb < 0 && feasible; d *= 0.1) {
      const Eigen::VectorXd across = fp.xf + d * fp.a;
      const QpResult qp = ref_.solve(S_.to_theta(across));
      if (qp.status != QpStatus::Optimal) {
        feasible = false;
        break;
      }
      bool scan = false;
      nb = loc_->locate_if(across, &qp, scan, std::min(Locator::kTol, 0.1 * d), [&](int c) {
        return c != fp.region && loc_->contains(c, fp.xf, Locator::kTol);
      });
    }
    return nb;
  }

  // A region thinner than the smallest step (a sliver of a near-LICQ active set, its law steep)
  // may lie between r and the region found: the true neighbour is the one that meets the facet
  // point most closely. `v`: how far the facet point lies outside it.
  int closest_neighbour(const FacetPoint& fp, int nb, double& v) const {
    v = (S_.A[nb] * fp.xf - S_.b[nb]).maxCoeff();
    if (v <= kNeighbourReach) return nb;
    std::vector<int> near;
    // The index returns every region whose box (widened by kTol) holds xf, and more.
    loc_->candidates(fp.xf, 2 * Locator::kTol, near);
    for (const int c : near) {
      if (c == fp.region || c == nb) continue;
      if (((fp.xf - boxes_.lo[c]).array() < -Locator::kTol).any() ||
          ((boxes_.hi[c] - fp.xf).array() < -Locator::kTol).any())
        continue;
      const double vc = (S_.A[c] * fp.xf - S_.b[c]).maxCoeff();
      if (vc < v) {
        v = vc;
        nb = c;
      }
    }
    return nb;
  }

  // Both laws at the facet point. The two H-representations need not put the shared facet at the
  // same place to the last bit: a steep law's multiplier row carries its rounding (1e-13 for
  // |K| ~ 1e7 in the unit box), so xf, on r's facet, may lie a misfit v outside nb. Continuous
  // laws then differ at xf by up to |(K_r - K_nb) D| v, which is what a steep sliver and its
  // neighbour show on the 4-block tracking MPC (v = 1e-13..4e-13, jumps 1.2e-7..1.8e-7, both
  // laws exact on their own side). That much is allowed, for a misfit of at most kMaxMisfit; a
  // wrong law shows at points both regions hold.
  void compare_laws(const FacetPoint& fp, int nb, double v, ContinuityTally& t) {
    const Region &R = part_.regions[fp.region], &N = part_.regions[nb];
    ++t.tested;
    const Eigen::VectorXd thf = S_.to_theta(fp.xf);
    const Eigen::VectorXd zr = law(R, thf), zn = law(N, thf);
    const double jump = rel_error(zr, zn);
    const double misfit = std::clamp(v, 0.0, kMaxMisfit);
    const Eigen::MatrixXd dK = (R.K - N.K) * S_.D.asDiagonal();
    const double allowed =
        dK.cwiseAbs().rowwise().sum().maxCoeff() * misfit / std::max(1.0, zn.cwiseAbs().maxCoeff());
    t.worst = std::max(t.worst, jump);
    if (!(jump > kJumpTolerances * opt_.tol + allowed)) return;
    if (sliver_explains(ref_, S_, R, N, fp.xf, fp.a, opt_.sliver_width, opt_.tol)) {
      ++t.slivers;
      t.sliver_jump = std::max(t.sliver_jump, jump);
      return;
    }
    ++t.jumps;
    t.unexplained = std::max(t.unexplained, jump - allowed);
    std::lock_guard<std::mutex> lock(mu_);
    if (rep_.discontinuity_details.size() < kMaxDetails)
      rep_.discontinuity_details.push_back(
          {{"region", fp.region},
           {"facet_row", fp.row},
           {"neighbour", nb},
           {"jump", jump},
           {"misfit", misfit},
           {"allowed", allowed},
           {"theta", std::vector<double>(thf.data(), thf.data() + thf.size())},
           {"region_radius", R.radius},
           {"neighbour_radius", N.radius},
           {"region_K_norm", R.K.norm()},
           {"neighbour_K_norm", N.K.norm()},
           {"region_active", R.active},
           {"neighbour_active", N.active}});
  }

  const Partition& part_;
  const CheckOptions& opt_;
  CheckReport rep_;
  const Reference ref_;
  const ScaledRegions S_;
  const unsigned threads_;
  Phases phase_;
  const std::size_t nr_;
  const int p_;
  RegionBoxes boxes_;
  std::unique_ptr<Locator> loc_;
  std::mutex mu_;
  // The overlap sweep's start points (the centres), prefilter directions and extents along them.
  std::vector<Eigen::VectorXd> x0_;
  mutable std::vector<Eigen::VectorXd> elo_, ehi_;
  std::unique_ptr<std::once_flag[]> extents_once_;
  const OverlapProof* proof_ = nullptr;  // during a sweep after the proof
  Eigen::MatrixXd U_;
};

}  // namespace

nlohmann::json CheckReport::to_json() const {
  nlohmann::json phases = nlohmann::json::object();
  for (const auto& [name, sec] : phase_seconds) phases[name] = sec;
  return {{"regions", regions},
          {"samples", samples},
          {"infeasible", infeasible},
          {"uncovered", uncovered},
          {"covered_infeasible", covered_infeasible},
          {"infeasible_scanned", infeasible_scanned},
          {"located_by_scan", located_by_scan},
          {"exact_second_opinions", exact_second_opinions},
          {"max_error", max_error},
          {"max_center_error", max_center_error},
          {"bad_centers", bad_centers},
          {"overlaps", overlaps},
          {"overlap_pairs_tested", overlap_pairs_tested},
          {"overlap_candidate_pairs", overlap_candidate_pairs},
          {"overlap_pairs_separated", overlap_pairs_separated},
          {"overlap_check_complete", overlap_check_complete},
          {"overlap_method", overlap_method},
          {"overlap_proof", overlap_proof},
          {"facets_tested", facets_tested},
          {"discontinuities", discontinuities},
          {"facets_without_neighbour", facets_without_neighbour},
          {"max_jump", max_jump},
          {"max_unexplained_jump", max_unexplained_jump},
          {"jumps_across_slivers", jumps_across_slivers},
          {"max_sliver_jump", max_sliver_jump},
          {"seconds", seconds},
          {"phase_seconds", phases},
          {"ok", ok()},
          {"failures", failures},
          {"discontinuity_details", discontinuity_details},
          {"overlap_details", overlap_details}};
}

CheckReport check_partition(const Partition& part, const Problem& P, const CheckOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckReport rep = Checker(part, P, opt).run();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace empc::mpqp
