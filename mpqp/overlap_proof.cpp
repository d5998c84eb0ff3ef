#include "mpqp/overlap_proof.hpp"

#include <algorithm>
#include <numeric>
#include <utility>

#include "common/parallel.hpp"
#include "mpqp/lp.hpp"

namespace empc::mpqp {

namespace {

// Reference points tried (the centres of the largest regions first) before the proof gives up.
constexpr int kReferenceTries = 8;
// Facet rows parallel to the facet's own normal, within this (unit rows): they bound nothing
// inside the facet's hyperplane.
constexpr double kParallelRow = 1e-12;

// Whether x0 lies inside region r0 and outside all others, at distance > kPlaneTol from every
// region's every row (on no facet hyperplane: the segments of the argument are generic).
bool valid_reference(const ScaledRegions& S, int r0, const Eigen::VectorXd& x0) {
  for (std::size_t r = 0; r < S.A.size(); ++r) {
    const Eigen::VectorXd v = S.A[r] * x0 - S.b[r];
    if (v.cwiseAbs().minCoeff() <= kPlaneTol) return false;
    const bool inside = v.maxCoeff() < 0;
    if (inside != (static_cast<int>(r) == r0)) return false;
  }
  return true;
}

// A far facet G = {x in region j : a_g x = b_g} in coordinates y of its hyperplane:
// x = xf + N y, G = {y : C y <= d}.
struct Facet {
  int region = -1, row = -1;
  Eigen::VectorXd xf;  // a point of G (y = 0)
  Eigen::MatrixXd N, C;
  Eigen::VectorXd d;
};

// An orthonormal basis of the complement of the unit vector a (a Householder reflection's
// columns other than the one that maps to a).
Eigen::MatrixXd complement(const Eigen::VectorXd& a) {
  const Eigen::Index p = a.size();
  Eigen::VectorXd v = a;
  v(0) += a(0) >= 0 ? 1.0 : -1.0;
  const Eigen::MatrixXd Q =
      Eigen::MatrixXd::Identity(p, p) - 2.0 * v * v.transpose() / v.squaredNorm();
  return Q.rightCols(p - 1);
}

// G's rows in y; false when an LP or a row fails (the facet is then unmatched).
// `start`: a point inside region j (its centre).
bool facet_rows(const ScaledRegions& S, int j, int g, const Eigen::VectorXd& start, Facet& F) {
  const Eigen::MatrixXd& A = S.A[j];
  const Eigen::VectorXd& b = S.b[j];
  const Eigen::Index p = A.cols();
  F.region = j;
  F.row = g;
  // A point of G: the maximum of a_g x over the region (row g is irredundant).
  const LpResult on = solve_lp(-A.row(g).transpose(), A, b, start);
  if (on.status != LpStatus::Optimal || on.x.dot(A.row(g)) < b(g) - kPlaneTol) return false;
  F.xf = on.x;
  F.N = complement(A.row(g).transpose());
  F.C.resize(A.rows(), p - 1);
  F.d.resize(A.rows());
  Eigen::Index k = 0;
  for (Eigen::Index l = 0; l < A.rows(); ++l) {
    if (l == g) continue;
    const Eigen::RowVectorXd c = A.row(l) * F.N;
    const double dl = b(l) - A.row(l).dot(F.xf);
    const double nc = c.norm();
    if (nc < kParallelRow) {
      if (dl < -kPlaneTol) return false;  // G empty: cannot be, the row set is inconsistent
      continue;
    }
    F.C.row(k) = c / nc;
    F.d(k++) = std::max(dl, 0.0) / nc;
  }
  F.C.conservativeResize(k, p - 1);
  F.d.conservativeResize(k);
  return true;
}

bool opposite(const ScaledRegions& S, int i, Eigen::Index f, int j, Eigen::Index g) {
  return (S.A[i].row(f) + S.A[j].row(g)).cwiseAbs().maxCoeff() <= kPlaneTol &&
         std::abs(S.b[i](f) + S.b[j](g)) <= kPlaneTol;
}

// Whether the halfspace a x <= beta holds G: a row of G's region implies it (same normal, an
// offset as large), or G's region's box lies in it, or an LP over G says so.
bool holds(const ScaledRegions& S, const RegionBoxes& boxes, const Facet& F,
           const Eigen::RowVectorXd& a, double beta, long& lps) {
  const Eigen::MatrixXd& Aj = S.A[F.region];
  for (Eigen::Index k = 0; k < Aj.rows(); ++k)
    if ((Aj.row(k) - a).cwiseAbs().maxCoeff() <= kPlaneTol && S.b[F.region](k) <= beta + kPlaneTol)
      return true;
  const Eigen::VectorXd &lo = boxes.lo[F.region], &hi = boxes.hi[F.region];
  double m = 0.0;  // max of a x over the box
  for (Eigen::Index q = 0; q < a.size(); ++q) m += a(q) * (a(q) > 0 ? hi(q) : lo(q));
  if (m <= beta + kPlaneTol) return true;
  ++lps;
  const Eigen::VectorXd c = -(a * F.N).transpose();
  const LpResult r = solve_lp(c, F.C, F.d, Eigen::VectorXd::Zero(F.C.cols()));
  return r.status == LpStatus::Optimal && a.dot(F.xf) - r.value <= beta + kPlaneTol;
}

// Whether region i holds all of G (every row of i but the matched one f holds it).
bool region_holds(const ScaledRegions& S, const RegionBoxes& boxes, const Facet& F, int i,
                  Eigen::Index f, long& lps) {
  for (Eigen::Index l = 0; l < S.A[i].rows(); ++l)
    if (l != f && !holds(S, boxes, F, S.A[i].row(l), S.b[i](l), lps)) return false;
  return true;
}

// The near facet (region, row) that holds the far facet G, or (-1, -1).
std::pair<int, int> match(const ScaledRegions& S, const RegionBoxes& boxes, const Locator& loc,
                          const Facet& F, std::vector<int>& near, long& lps) {
  loc.candidates(F.xf, kPlaneTol, near);
  for (const int i : near) {
    if (i == F.region) continue;
    for (Eigen::Index f = 0; f < S.A[i].rows(); ++f)
      if (opposite(S, i, f, F.region, F.row) && region_holds(S, boxes, F, i, f, lps))
        return {i, static_cast<int>(f)};
  }
  return {-1, -1};
}

bool separated(const ScaledRegions& S, int i, int j) {
  for (Eigen::Index k = 0; k < S.A[i].rows(); ++k)
    for (Eigen::Index l = 0; l < S.A[j].rows(); ++l)
      if (opposite(S, i, k, j, l)) return true;
  return false;
}

// One far facet's match: (far region, far row) -> (near region, near row).
struct Match {
  int j, g, i, f;
};

// (D): far facets matched to the same near facet must have regions separated by opposite rows.
// Returns the far facets that fail it.
std::vector<Match> unseparated(const ScaledRegions& S, std::vector<Match> m) {
  std::sort(m.begin(), m.end(), [](const Match& a, const Match& b) {
    return std::make_pair(a.i, a.f) < std::make_pair(b.i, b.f);
  });
  std::vector<Match> out;
  for (std::size_t a = 0; a < m.size();) {
    std::size_t e = a;
    while (e < m.size() && m[e].i == m[a].i && m[e].f == m[a].f) ++e;
    for (std::size_t u = a; u < e; ++u)
      for (std::size_t v = a; v < e; ++v)
        if (u != v && !separated(S, m[u].j, m[v].j)) {
          out.push_back(m[u]);
          break;
        }
    a = e;
  }
  return out;
}

int reference_region(const ScaledRegions& S, const RegionBoxes& boxes, Eigen::VectorXd& x0) {
  const std::size_t nr = S.A.size();
  std::vector<int> order(nr);
  std::iota(order.begin(), order.end(), 0);
  // Widest boxes first: cheap stand-ins for the largest regions.
  auto width = [&](int r) { return (boxes.hi[r] - boxes.lo[r]).minCoeff(); };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return width(a) > width(b); });
  for (std::size_t t = 0; t < std::min<std::size_t>(nr, kReferenceTries); ++t) {
    const int r = order[t];
    const Ball ball = chebyshev_ball(S.A[r], S.b[r], 0.5 * (boxes.lo[r] + boxes.hi[r]), 10.0);
    if (!(ball.radius > 2 * kPlaneTol)) continue;
    if (valid_reference(S, r, ball.center)) {
      x0 = ball.center;
      return r;
    }
  }
  return -1;
}

}  // namespace

OverlapProof prove_no_overlap(const ScaledRegions& S, const RegionBoxes& boxes, const Locator& loc,
                              const std::vector<Eigen::VectorXd>& centres, unsigned threads) {
  OverlapProof out;
  const std::size_t nr = S.A.size();
  out.unmatched.assign(nr, 1);
  Eigen::VectorXd x0;
  out.reference = reference_region(S, boxes, x0);
  if (out.reference < 0) {
    out.unmatched_regions = static_cast<long>(nr);
    return out;
  }
  std::vector<std::vector<Match>> matched(nr);
  std::vector<long> far(nr, 0), failed(nr, 0), lps(nr, 0);
  parallel_for(
      nr,
      [&](std::size_t r) {
        const int j = static_cast<int>(r);
        std::vector<int> near;
        const Eigen::VectorXd v = S.A[r] * x0 - S.b[r];
        for (Eigen::Index g = 0; g < v.size(); ++g) {
          if (v(g) < 0) continue;  // a near facet
          ++far[r];
          Facet F;
          std::pair<int, int> m{-1, -1};
          if (facet_rows(S, j, static_cast<int>(g), centres[r], F))
            m = match(S, boxes, loc, F, near, lps[r]);
          if (m.first < 0)
            ++failed[r];
          else
            matched[r].push_back({j, static_cast<int>(g), m.first, m.second});
        }
      },
      threads);
  std::vector<Match> all;
  for (std::size_t r = 0; r < nr; ++r) {
    out.far_facets += far[r];
    out.containment_lps += lps[r];
    all.insert(all.end(), matched[r].begin(), matched[r].end());
  }
  for (const Match& m : unseparated(S, std::move(all))) ++failed[static_cast<std::size_t>(m.j)];
  for (std::size_t r = 0; r < nr; ++r) {
    out.unmatched[r] = failed[r] > 0;
    out.unmatched_far_facets += failed[r];
    out.unmatched_regions += failed[r] > 0;
  }
  out.complete = out.unmatched_far_facets == 0;
  return out;
}

}  // namespace empc::mpqp
