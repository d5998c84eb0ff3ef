#include "mpqp/check.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <mutex>

#include "common/parallel.hpp"
#include "mpqp/exact_qp.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/polytope.hpp"
#include "mpqp/qp_primal.hpp"
#include "mpqp/region_locator.hpp"

namespace empc::mpqp {

namespace {

// The largest misfit between two regions' copies of a shared facet (unit-box units) that the
// continuity check takes as rounding: the solver's own redundancy tolerance for steep laws goes
// down to 1e-13, and a misfit beyond 1e-10 is a gap or an overlap, not rounding.
constexpr double kMaxMisfit = 1e-10;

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
void region_extents(const ScaledRegions& S, const std::vector<Eigen::VectorXd>& x0,
                    const Eigen::MatrixXd& U, std::vector<Eigen::VectorXd>& lo,
                    std::vector<Eigen::VectorXd>& hi, unsigned threads) {
  const std::size_t nr = S.A.size();
  lo.assign(nr, Eigen::VectorXd());
  hi.assign(nr, Eigen::VectorXd());
  parallel_for(
      nr,
      [&](std::size_t r) {
        lo[r] = Eigen::VectorXd::Constant(U.cols(), -1e300);
        hi[r] = Eigen::VectorXd::Constant(U.cols(), 1e300);
        for (Eigen::Index d = 0; d < U.cols(); ++d) {
          const Eigen::VectorXd u = U.col(d);
          const LpResult a = solve_lp(-u, S.A[r], S.b[r], x0[r]);
          if (a.status == LpStatus::Optimal) hi[r](d) = u.dot(a.x);
          const LpResult b = solve_lp(u, S.A[r], S.b[r], x0[r]);
          if (b.status == LpStatus::Optimal) lo[r](d) = u.dot(b.x);
        }
      },
      threads);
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
      if (Ai.row(k).dot(Aj.row(l)) > -0.999) continue;
      double m = 0.0;  // min of e'x over the box
      for (Eigen::Index q = 0; q < Ai.cols(); ++q) {
        const double e = Ai(k, q) + Aj(l, q);
        m += e * (e > 0 ? lo(q) : hi(q));
      }
      if (S.b[i](k) + S.b[j](l) - m <= margin) return true;
    }
  return false;
}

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
          {"discontinuity_details", discontinuity_details}};
}

CheckReport check_partition(const Partition& part, const Problem& P, const CheckOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckReport rep;
  rep.regions = static_cast<long>(part.regions.size());
  const int p = P.p();
  const Reference ref(P);
  const ScaledRegions S = scale_regions(part);
  std::mutex mu;
  const unsigned threads = opt.threads ? opt.threads : default_threads();
  Phases phase(rep, opt.progress);
  const std::size_t nr = part.regions.size();
  // Bounding boxes of the regions (in s): for the overlap sweep, the continuity scan and the
  // spatial index of the searches.
  const RegionBoxes boxes = region_boxes(part, S, threads);
  const std::vector<Eigen::VectorXd>&lo = boxes.lo, &hi = boxes.hi;
  const Locator loc(part, S, &boxes, opt.index);
  phase.done("bounding boxes and index", std::to_string(nr) + " regions");

  // Coverage and optimality at samples.
  const long chunk = 500;
  const long chunks = (opt.samples + chunk - 1) / chunk;
  parallel_for(
      static_cast<std::size_t>(chunks),
      [&](std::size_t ci) {
        CheckReport local;
        for (long i = static_cast<long>(ci) * chunk;
             i < std::min(opt.samples, static_cast<long>(ci + 1) * chunk); ++i) {
          Eigen::VectorXd s(p);
          std::uint64_t h = splitmix(opt.seed * 0x100000001b3ull + static_cast<std::uint64_t>(i));
          for (int q = 0; q < p; ++q) {
            h = splitmix(h);
            s(q) = -1.0 + 2.0 * (static_cast<double>(h >> 11) * 0x1.0p-53);
          }
          const Eigen::VectorXd th = S.to_theta(s);
          ++local.samples;
          const QpResult qp = ref.solve(th);
          bool scan = false;
          if (qp.status != QpStatus::Optimal) {
            ++local.infeasible;
            if (local.infeasible_scanned < opt.infeasible_scans / static_cast<long>(chunks) + 1) {
              ++local.infeasible_scanned;
              // A point the QP calls infeasible must lie in no region (beyond the tolerance).
              if (loc.locate(s, nullptr, scan) >= 0) ++local.covered_infeasible;
            }
            continue;
          }
          const int r = loc.locate(s, &qp, scan);
          if (scan) ++local.located_by_scan;
          if (r < 0) {
            ++local.uncovered;
            continue;
          }
          local.max_error = std::max(
              local.max_error,
              ref.error(law(part.regions[r], th), th, qp, opt.tol, local.exact_second_opinions));
        }
        std::lock_guard<std::mutex> lock(mu);
        rep.samples += local.samples;
        rep.infeasible += local.infeasible;
        rep.infeasible_scanned += local.infeasible_scanned;
        rep.covered_infeasible += local.covered_infeasible;
        rep.uncovered += local.uncovered;
        rep.located_by_scan += local.located_by_scan;
        rep.exact_second_opinions += local.exact_second_opinions;
        rep.max_error = std::max(rep.max_error, local.max_error);
      },
      threads);

  phase.done("samples", std::to_string(rep.samples) + " samples, " +
                            std::to_string(rep.located_by_scan) + " located by search");

  // Optimality at the Chebyshev centres.
  parallel_for(
      part.regions.size(),
      [&](std::size_t r) {
        const Region& R = part.regions[r];
        long exact = 0;
        const double e = ref.error(law(R, R.center), R.center, ref.solve(R.center), opt.tol, exact);
        std::lock_guard<std::mutex> lock(mu);
        rep.exact_second_opinions += exact;
        if (e < 0) {
          ++rep.bad_centers;
          return;
        }
        rep.max_center_error = std::max(rep.max_center_error, e);
        if (e > opt.tol) ++rep.bad_centers;
      },
      threads);
  rep.max_error = std::max(rep.max_error, rep.max_center_error);
  phase.done("centres");

  // Overlaps: a sweep over the first coordinate of the bounding boxes gives the candidate pairs;
  // a pair one of whose rows leaves the other's box a slab thinner than the margin cannot overlap
  // by the LP's criterion (Chebyshev radius > margin); the other pairs go to an LP.
  if (opt.overlaps && nr > 1) {
    std::vector<int> order(nr);
    for (std::size_t r = 0; r < nr; ++r) order[r] = static_cast<int>(r);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return lo[a](0) < lo[b](0); });
    const double margin = 1e-7;
    std::vector<Eigen::VectorXd> x0(nr), elo, ehi;
    for (std::size_t r = 0; r < nr; ++r) x0[r] = S.to_s(part.regions[r].center);
    const Eigen::MatrixXd U =
        opt.overlap_prefilter ? separating_directions(S, x0) : Eigen::MatrixXd(p, 0);
    region_extents(S, x0, U, elo, ehi, threads);
    phase.done("extents", std::to_string(U.cols()) + " directions");
    std::atomic<long> lp_pairs{0};
    parallel_for(
        nr,
        [&](std::size_t a) {
          long candidates = 0, separated = 0, lps = 0, overlaps = 0;
          bool budget = false;
          const int i = order[a];
          for (std::size_t b = a + 1; b < nr; ++b) {
            const int j = order[b];
            if (lo[j](0) >= hi[i](0) - margin) break;
            bool meet = true;
            for (int q = 1; q < p && meet; ++q)
              meet = lo[j](q) < hi[i](q) - margin && lo[i](q) < hi[j](q) - margin;
            if (!meet) continue;
            ++candidates;
            // Extents along u that overlap by at most the margin: the regions meet at most in a
            // slab {u'x in [lo, lo + margin]}, whose Chebyshev radius is <= margin / 2.
            bool apart = false;
            for (Eigen::Index d = 0; d < U.cols() && !apart; ++d)
              apart = elo[j](d) >= ehi[i](d) - margin || elo[i](d) >= ehi[j](d) - margin;
            // The intersection lies in both boxes: the row tests bound over their intersection.
            if (!apart && opt.overlap_prefilter) {
              const Eigen::VectorXd blo = lo[i].cwiseMax(lo[j]), bhi = hi[i].cwiseMin(hi[j]);
              apart = separated_by_row(S, i, blo, bhi, margin) ||
                      separated_by_row(S, j, blo, bhi, margin) ||
                      separated_by_facet(S, i, j, blo, bhi, margin);
            }
            if (apart) {
              ++separated;
              continue;
            }
            if (lp_pairs.fetch_add(1) >= opt.max_overlap_pairs) {
              budget = true;  // the safety limit on LPs: the check is then incomplete
              break;
            }
            ++lps;
            Eigen::MatrixXd A(S.A[i].rows() + S.A[j].rows(), p);
            Eigen::VectorXd bb(A.rows());
            A << S.A[i], S.A[j];
            bb << S.b[i], S.b[j];
            const Ball ball = chebyshev_ball(A, bb, S.to_s(part.regions[i].center), 10.0);
            if (ball.radius > margin) ++overlaps;
          }
          std::lock_guard<std::mutex> lock(mu);
          rep.overlap_candidate_pairs += candidates;
          rep.overlap_pairs_separated += separated;
          rep.overlap_pairs_tested += lps;
          rep.overlaps += overlaps;
          if (budget) rep.overlap_check_complete = false;
        },
        threads);
    phase.done("overlaps", std::to_string(rep.overlap_candidate_pairs) + " candidate pairs, " +
                               std::to_string(rep.overlap_pairs_separated) + " separated, " +
                               std::to_string(rep.overlap_pairs_tested) + " LPs");
  }

  // Continuity: each facet's Chebyshev centre, the region just across it, both laws there.
  if (opt.continuity) {
    parallel_for(
        nr,
        [&](std::size_t r) {
          const Eigen::MatrixXd& A = S.A[r];
          const Eigen::VectorXd& b = S.b[r];
          const Eigen::VectorXd x0 = S.to_s(part.regions[r].center);
          std::vector<int> rows(static_cast<std::size_t>(A.rows()));
          for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
          long tested = 0, jumps = 0, gaps = 0, slivers = 0;
          double worst = 0.0, unexplained = 0.0, sliver_jump = 0.0;
          std::vector<int> near;
          for (int f = 0; f < A.rows(); ++f) {
            const LpResult on = solve_lp(-A.row(f).transpose(), A, b, x0);
            if (on.status != LpStatus::Optimal) continue;
            const Ball fb = facet_ball(A, b, rows, f, on.x);
            const Eigen::VectorXd xf = fb.radius > 0 ? fb.center : on.x;
            if ((xf + 1e-6 * A.row(f).transpose()).cwiseAbs().maxCoeff() > 1.0)
              continue;  // a box facet
            // Step across at shrinking distances until the region found there holds the facet
            // point itself: a region thinner than the step (a steep law in a sliver) may lie in
            // between, and laws of regions that do not meet are not comparable. Both laws are
            // then evaluated at the facet point, which both regions hold.
            int nb = -1;
            bool feasible = true;
            for (double d = 1e-6; d >= 1e-9 && nb < 0 && feasible; d *= 0.1) {
              const Eigen::VectorXd across = xf + d * A.row(f).transpose();
              const QpResult qp = ref.solve(S.to_theta(across));
              if (qp.status != QpStatus::Optimal) {
                feasible = false;  // the feasible set ends here
                break;
              }
              bool scan = false;
              nb = loc.locate_if(across, &qp, scan, std::min(Locator::kTol, 0.1 * d), [&](int c) {
                return c != static_cast<int>(r) && loc.contains(c, xf, Locator::kTol);
              });
            }
            if (!feasible) continue;
            if (nb < 0) {
              ++gaps;  // no region across reaches this facet: a sliver of the box is uncovered
              continue;
            }
            // A region thinner than the smallest step (a sliver of a near-LICQ active set, its
            // law steep) may lie between r and the region found: the true neighbour is the one
            // that meets the facet point most closely.
            double v = (S.A[nb] * xf - S.b[nb]).maxCoeff();
            if (v > 1e-13) {
              // The index returns every region whose box (widened by kTol) holds xf, and more.
              loc.candidates(xf, 2 * Locator::kTol, near);
              for (const int c : near) {
                if (c == static_cast<int>(r) || c == nb) continue;
                if (((xf - lo[c]).array() < -Locator::kTol).any() ||
                    ((hi[c] - xf).array() < -Locator::kTol).any())
                  continue;
                const double vc = (S.A[c] * xf - S.b[c]).maxCoeff();
                if (vc < v) {
                  v = vc;
                  nb = c;
                }
              }
            }
            ++tested;
            const Eigen::VectorXd thf = S.to_theta(xf);
            const Eigen::VectorXd zr = law(part.regions[r], thf), zn = law(part.regions[nb], thf);
            const double jump = rel_error(zr, zn);
            // The two H-representations need not put the shared facet at the same place to the
            // last bit: a steep law's multiplier row carries its rounding (1e-13 for |K| ~ 1e7
            // in the unit box), so xf, on r's facet, may lie a misfit v outside nb. Continuous
            // laws then differ at xf by up to |(K_r - K_nb) D| v, which is what a steep sliver
            // and its neighbour show on the 4-block tracking MPC (v = 1e-13..4e-13, jumps
            // 1.2e-7..1.8e-7, both laws exact on their own side). That much is allowed, for a
            // misfit of at most kMaxMisfit; a wrong law shows at points both regions hold.
            const double misfit = std::clamp(v, 0.0, kMaxMisfit);
            const Eigen::MatrixXd dK = (part.regions[r].K - part.regions[nb].K) * S.D.asDiagonal();
            const double allowed = dK.cwiseAbs().rowwise().sum().maxCoeff() * misfit /
                                   std::max(1.0, zn.cwiseAbs().maxCoeff());
            worst = std::max(worst, jump);
            if (jump > 10 * opt.tol + allowed &&
                sliver_explains(ref, S, part.regions[r], part.regions[nb], xf, A.row(f).transpose(),
                                opt.sliver_width, opt.tol)) {
              ++slivers;
              sliver_jump = std::max(sliver_jump, jump);
            } else if (jump > 10 * opt.tol + allowed) {
              ++jumps;
              unexplained = std::max(unexplained, jump - allowed);
              const Region &R = part.regions[r], &N = part.regions[static_cast<std::size_t>(nb)];
              std::lock_guard<std::mutex> lock(mu);
              if (rep.discontinuity_details.size() < 20)
                rep.discontinuity_details.push_back(
                    {{"region", r},
                     {"facet_row", f},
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
          }
          std::lock_guard<std::mutex> lock(mu);
          rep.facets_tested += tested;
          rep.discontinuities += jumps;
          rep.facets_without_neighbour += gaps;
          rep.max_jump = std::max(rep.max_jump, worst);
          rep.max_unexplained_jump = std::max(rep.max_unexplained_jump, unexplained);
          rep.jumps_across_slivers += slivers;
          rep.max_sliver_jump = std::max(rep.max_sliver_jump, sliver_jump);
        },
        threads);
    std::sort(rep.discontinuity_details.begin(), rep.discontinuity_details.end(),
              [](const nlohmann::json& a, const nlohmann::json& b) {
                return std::make_pair(a["region"].get<long>(), a["facet_row"].get<long>()) <
                       std::make_pair(b["region"].get<long>(), b["facet_row"].get<long>());
              });
    phase.done("continuity", std::to_string(rep.facets_tested) + " facets");
  }

  if (rep.uncovered > 0)
    rep.failures.push_back(std::to_string(rep.uncovered) + " feasible samples lie in no region");
  if (rep.covered_infeasible > 0)
    rep.failures.push_back(std::to_string(rep.covered_infeasible) +
                           " samples the QP calls infeasible lie in a region");
  if (rep.max_error > opt.tol)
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
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace empc::mpqp
