#include "mpqp/check.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <unordered_map>

#include "common/parallel.hpp"
#include "mpqp/active_set.hpp"
#include "mpqp/lp.hpp"
#include "mpqp/polytope.hpp"
#include "mpqp/qp_primal.hpp"

namespace empc::mpqp {

namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// The reference QP of the checks.
using ReferenceQp = PrimalQp;

struct Reference {
  const Problem& P;
  ReferenceQp qp;
  explicit Reference(const Problem& pb) : P(pb), qp(pb.H, pb.A) {}
  QpResult solve(const Eigen::VectorXd& th) const {
    return qp.solve(P.f + P.F * th, P.b + P.B * th);
  }
};

// Regions in unit-box coordinates s (theta = c + D s) with unit rows: tolerances mean the same in
// every direction there.
struct ScaledRegions {
  std::vector<Eigen::MatrixXd> A;
  std::vector<Eigen::VectorXd> b;
  Eigen::VectorXd c, D;
  Eigen::VectorXd to_s(const Eigen::VectorXd& th) const { return (th - c).cwiseQuotient(D); }
  Eigen::VectorXd to_theta(const Eigen::VectorXd& s) const { return c + D.cwiseProduct(s); }
};

ScaledRegions scale_regions(const Partition& part) {
  ScaledRegions S;
  S.c = 0.5 * (part.theta_lb + part.theta_ub);
  S.D = (0.5 * (part.theta_ub - part.theta_lb)).cwiseMax(1e-300);
  for (const Region& r : part.regions) {
    Eigen::MatrixXd A = r.Ath * S.D.asDiagonal();
    Eigen::VectorXd b = r.bth - r.Ath * S.c;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      const double nrm = A.row(i).norm();
      if (nrm > 0) {
        A.row(i) /= nrm;
        b(i) /= nrm;
      }
    }
    S.A.push_back(std::move(A));
    S.b.push_back(std::move(b));
  }
  return S;
}

class Locator {
 public:
  Locator(const Partition& part, const ScaledRegions& S) : part_(part), S_(S) {
    for (std::size_t r = 0; r < part.regions.size(); ++r)
      by_active_.emplace(part.regions[r].active, static_cast<int>(r));
  }
  bool contains(int r, const Eigen::VectorXd& s, double tol) const {
    return S_.A[r].rows() == 0 || (S_.A[r] * s - S_.b[r]).maxCoeff() <= tol;
  }
  // The region containing s: first the ones named by the QP's active sets, then a full scan.
  int locate(const Eigen::VectorXd& s, const QpResult* qp, bool& by_scan) const {
    return locate_if(s, qp, by_scan, kTol, [](int) { return true; });
  }
  // The same among the regions `accept` takes, with containment tolerance `tol`.
  template <class Accept>
  int locate_if(const Eigen::VectorXd& s, const QpResult* qp, bool& by_scan, double tol,
                const Accept& accept) const {
    by_scan = false;
    if (qp) {
      std::vector<std::vector<int>> hints{qp->active};
      std::vector<int> strong;
      const double eps = 1e-9 * (1.0 + qp->lambda.cwiseAbs().maxCoeff());
      for (int i : qp->active)
        if (qp->lambda(i) > eps) strong.push_back(i);
      hints.push_back(strong);
      for (const auto& h : hints) {
        const auto it = by_active_.find(h);
        if (it != by_active_.end() && accept(it->second) && contains(it->second, s, tol))
          return it->second;
      }
    }
    by_scan = true;
    for (std::size_t r = 0; r < part_.regions.size(); ++r)
      if (accept(static_cast<int>(r)) && contains(static_cast<int>(r), s, tol))
        return static_cast<int>(r);
    return -1;
  }
  static constexpr double kTol = 1e-9;

 private:
  const Partition& part_;
  const ScaledRegions& S_;
  std::unordered_map<std::vector<int>, int, ActiveSetHash> by_active_;
};

double rel_error(const Eigen::VectorXd& z, const Eigen::VectorXd& ref) {
  return (z - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
}

Eigen::VectorXd law(const Region& r, const Eigen::VectorXd& th) {
  return r.K * th + r.k;
}

}  // namespace

nlohmann::json CheckReport::to_json() const {
  return {{"regions", regions},
          {"samples", samples},
          {"infeasible", infeasible},
          {"uncovered", uncovered},
          {"covered_infeasible", covered_infeasible},
          {"infeasible_scanned", infeasible_scanned},
          {"located_by_scan", located_by_scan},
          {"max_error", max_error},
          {"max_center_error", max_center_error},
          {"bad_centers", bad_centers},
          {"overlaps", overlaps},
          {"overlap_pairs_tested", overlap_pairs_tested},
          {"overlap_check_complete", overlap_check_complete},
          {"facets_tested", facets_tested},
          {"discontinuities", discontinuities},
          {"facets_without_neighbour", facets_without_neighbour},
          {"max_jump", max_jump},
          {"seconds", seconds},
          {"ok", ok()},
          {"failures", failures}};
}

CheckReport check_partition(const Partition& part, const Problem& P, const CheckOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckReport rep;
  rep.regions = static_cast<long>(part.regions.size());
  const int p = P.p();
  const Reference ref(P);
  const ScaledRegions S = scale_regions(part);
  const Locator loc(part, S);
  std::mutex mu;
  const unsigned threads = opt.threads ? opt.threads : default_threads();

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
          local.max_error = std::max(local.max_error, rel_error(law(part.regions[r], th), qp.z));
        }
        std::lock_guard<std::mutex> lock(mu);
        rep.samples += local.samples;
        rep.infeasible += local.infeasible;
        rep.infeasible_scanned += local.infeasible_scanned;
        rep.covered_infeasible += local.covered_infeasible;
        rep.uncovered += local.uncovered;
        rep.located_by_scan += local.located_by_scan;
        rep.max_error = std::max(rep.max_error, local.max_error);
      },
      threads);

  // Optimality at the Chebyshev centres.
  parallel_for(
      part.regions.size(),
      [&](std::size_t r) {
        const Region& R = part.regions[r];
        const QpResult qp = ref.solve(R.center);
        std::lock_guard<std::mutex> lock(mu);
        if (qp.status != QpStatus::Optimal) {
          ++rep.bad_centers;
          return;
        }
        const double e = rel_error(law(R, R.center), qp.z);
        rep.max_center_error = std::max(rep.max_center_error, e);
        if (e > opt.tol) ++rep.bad_centers;
      },
      threads);
  rep.max_error = std::max(rep.max_error, rep.max_center_error);

  // Overlaps: bounding boxes (in s), a sweep over the first coordinate, an LP for each candidate.
  const std::size_t nr = part.regions.size();
  // Bounding boxes of the regions (in s), for the overlap sweep and the continuity scan.
  std::vector<Eigen::VectorXd> lo(nr), hi(nr);
  if ((opt.overlaps && nr > 1) || opt.continuity)
    parallel_for(
        nr,
        [&](std::size_t r) {
          lo[r] = -Eigen::VectorXd::Ones(p);
          hi[r] = Eigen::VectorXd::Ones(p);
          const Eigen::VectorXd x0 = S.to_s(part.regions[r].center);
          for (int q = 0; q < p; ++q) {
            Eigen::VectorXd c = Eigen::VectorXd::Zero(p);
            c(q) = -1.0;
            const LpResult a = solve_lp(c, S.A[r], S.b[r], x0);
            if (a.status == LpStatus::Optimal) hi[r](q) = std::min(1.0, a.x(q));
            c(q) = 1.0;
            const LpResult b = solve_lp(c, S.A[r], S.b[r], x0);
            if (b.status == LpStatus::Optimal) lo[r](q) = std::max(-1.0, b.x(q));
          }
        },
        threads);
  if (opt.overlaps && nr > 1) {
    std::vector<int> order(nr);
    for (std::size_t r = 0; r < nr; ++r) order[r] = static_cast<int>(r);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return lo[a](0) < lo[b](0); });
    const double margin = 1e-7;
    std::vector<std::pair<int, int>> pairs;
    for (std::size_t a = 0; a < nr && rep.overlap_check_complete; ++a)
      for (std::size_t b = a + 1; b < nr; ++b) {
        const int i = order[a], j = order[b];
        if (lo[j](0) >= hi[i](0) - margin) break;
        bool meet = true;
        for (int q = 1; q < p && meet; ++q)
          meet = lo[j](q) < hi[i](q) - margin && lo[i](q) < hi[j](q) - margin;
        if (!meet) continue;
        if (static_cast<long>(pairs.size()) >= opt.max_overlap_pairs) {
          rep.overlap_check_complete = false;
          break;
        }
        pairs.emplace_back(i, j);
      }
    rep.overlap_pairs_tested = static_cast<long>(pairs.size());
    parallel_for(
        pairs.size(),
        [&](std::size_t k) {
          const auto [i, j] = pairs[k];
          Eigen::MatrixXd A(S.A[i].rows() + S.A[j].rows(), p);
          Eigen::VectorXd b(A.rows());
          A << S.A[i], S.A[j];
          b << S.b[i], S.b[j];
          const Ball ball = chebyshev_ball(A, b, S.to_s(part.regions[i].center), 10.0);
          if (ball.radius > margin) {
            std::lock_guard<std::mutex> lock(mu);
            ++rep.overlaps;
          }
        },
        threads);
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
          long tested = 0, jumps = 0, gaps = 0;
          double worst = 0.0;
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
            if (v > 1e-13)
              for (std::size_t c = 0; c < nr; ++c) {
                if (c == r || static_cast<int>(c) == nb) continue;
                if (((xf - lo[c]).array() < -Locator::kTol).any() ||
                    ((hi[c] - xf).array() < -Locator::kTol).any())
                  continue;
                const double vc = (S.A[c] * xf - S.b[c]).maxCoeff();
                if (vc < v) {
                  v = vc;
                  nb = static_cast<int>(c);
                }
              }
            ++tested;
            const Eigen::VectorXd thf = S.to_theta(xf);
            const double jump = rel_error(law(part.regions[r], thf), law(part.regions[nb], thf));
            worst = std::max(worst, jump);
            if (jump > 10 * opt.tol) ++jumps;
          }
          std::lock_guard<std::mutex> lock(mu);
          rep.facets_tested += tested;
          rep.discontinuities += jumps;
          rep.facets_without_neighbour += gaps;
          rep.max_jump = std::max(rep.max_jump, worst);
        },
        threads);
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
