#include "mpqp/overlap_proof.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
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
// Pieces a far facet may be split into among the near facets that hold it.
constexpr int kMaxPieces = 256;
// A piece of a far facet counts as empty when its Chebyshev radius r (inside the facet's
// hyperplane, at distance h from x0) has 4 p r <= kHiddenWidth h: what cuts along nearly equal
// rows of neighbours leave of their rounding (r ~ 1e-14 .. 2e-9 was seen), or the facet of a
// sliver. Why that bound: the piece is no wider than 2 sqrt(p) r in its thinnest direction, and
// everything behind it seen from x0 (where an overlap it hid could lie) at most 2 sqrt(p) / h
// times that within the box, so such an overlap lies in a slab of width <= kHiddenWidth: its
// Chebyshev radius is at most the LP pass's overlap margin (1e-7), which counts no overlap either.
constexpr double kHiddenWidth = 2e-7;
// How far (unit-box coordinates) a region may miss a piece's centre and still be tried as the
// one across: a choice only (the rows decide what it holds), generous for thin pieces.
constexpr double kCandidateReach = 1e-8;
// Radius cap of the Chebyshev LPs (the unit box's inradius is 1).
constexpr double kRadiusCap = 10.0;

// Whether x0 lies inside region r0 and outside all others, at distance > kPlaneTol from every
// region's every row (on no facet hyperplane: the segments of the argument are generic).
bool valid_reference(const ScaledRegions& S, int r0, const Eigen::VectorXd& x0) {
  for (std::size_t r = 0; r < S.A.size(); ++r) {
    const Eigen::VectorXd v = S.A[r] * x0 - S.b[r];
    if (v.size() > 0 && v.cwiseAbs().minCoeff() <= kPlaneTol) return false;
    const bool inside = v.size() == 0 || v.maxCoeff() < 0;  // no rows: the whole space
    if (inside != (static_cast<int>(r) == r0)) return false;
  }
  return true;
}

// A far facet G = {x in region j : a_g x = b_g} in coordinates y of its hyperplane:
// x = xf + N y, G = {y : C y <= d}.
struct Facet {
  int region = -1, row = -1;
  double distance = 0.0;  // of x0 from G's hyperplane
  Eigen::VectorXd xf;     // a point of G (y = 0)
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

// A convex piece of a far facet G, in G's coordinates y: {y : C y <= d}, with an interior point.
struct Piece {
  Eigen::MatrixXd C;
  Eigen::VectorXd d, y0;
  double radius = 0.0;          // its Chebyshev radius (negative: empty)
  std::vector<int> outside_of;  // regions whose rows cut it off (they hold none of it)
};

Piece make_piece(Eigen::MatrixXd C, Eigen::VectorXd d, const Eigen::VectorXd& hint) {
  Piece P{std::move(C), std::move(d), hint, 0.0, {}};
  if (P.C.cols() == 0) {  // p = 1: the facet is a point
    P.radius = P.d.size() == 0 || P.d.minCoeff() >= 0 ? 1.0 : -1.0;
    return P;
  }
  const Ball ball = chebyshev_ball(P.C, P.d, hint, kRadiusCap);
  P.y0 = ball.center;
  P.radius = ball.radius;
  return P;
}

// Whether the halfspace a x <= beta holds the piece: a row of G's region implies it (same
// normal, an offset as large), or G's region's box lies in it, or an LP over the piece says so.
bool holds(const ScaledRegions& S, const RegionBoxes& boxes, const Facet& F, const Piece& P,
           const Eigen::RowVectorXd& a, double beta, long& lps) {
  const Eigen::MatrixXd& Aj = S.A[F.region];
  for (Eigen::Index k = 0; k < Aj.rows(); ++k)
    if ((Aj.row(k) - a).cwiseAbs().maxCoeff() <= kPlaneTol && S.b[F.region](k) <= beta + kPlaneTol)
      return true;
  const Eigen::VectorXd &lo = boxes.lo[F.region], &hi = boxes.hi[F.region];
  double m = 0.0;  // max of a x over the box
  for (Eigen::Index q = 0; q < a.size(); ++q) m += a(q) * (a(q) > 0 ? hi(q) : lo(q));
  if (m <= beta + kPlaneTol) return true;
  if (P.C.cols() == 0) return a.dot(F.xf) <= beta + kPlaneTol;
  // Inside G's hyperplane the row is a x = a xf + (a N) y: a row of the piece with the same
  // direction bounds it (as where two regions meet facet to facet: their other rows agree on the
  // facet's hyperplane).
  const Eigen::RowVectorXd aN = a * F.N;
  const double na = aN.norm();
  if (na < kParallelRow) return a.dot(F.xf) <= beta + kPlaneTol;  // constant on the hyperplane
  for (Eigen::Index k = 0; k < P.C.rows(); ++k)
    if ((aN / na - P.C.row(k)).cwiseAbs().maxCoeff() <= kPlaneTol &&
        a.dot(F.xf) + na * P.d(k) <= beta + kPlaneTol)
      return true;
  ++lps;
  const LpResult r = solve_lp(-aN.transpose(), P.C, P.d, P.y0);
  return r.status == LpStatus::Optimal && a.dot(F.xf) - r.value <= beta + kPlaneTol;
}

// The rows of region i but f that do not hold the piece.
std::vector<int> failing_rows(const ScaledRegions& S, const RegionBoxes& boxes, const Facet& F,
                              const Piece& P, int i, Eigen::Index f, long& lps) {
  std::vector<int> out;
  for (Eigen::Index l = 0; l < S.A[i].rows(); ++l)
    if (l != f && !holds(S, boxes, F, P, S.A[i].row(l), S.b[i](l), lps))
      out.push_back(static_cast<int>(l));
  return out;
}

// P with one more row c x <= d (in x coordinates), in G's coordinates.
Piece cut(const Facet& F, const Piece& P, const Eigen::RowVectorXd& c, double d) {
  const Eigen::RowVectorXd cy = c * F.N;
  const double dy = d - c.dot(F.xf);
  const double nc = cy.norm();
  if (nc < kParallelRow) {  // constant on G's hyperplane: P or nothing
    Piece Q = P;
    if (dy < 0) Q.radius = -1.0;
    return Q;
  }
  Eigen::MatrixXd C(P.C.rows() + 1, P.C.cols());
  Eigen::VectorXd dd(P.d.size() + 1);
  C << P.C, cy / nc;
  dd << P.d, dy / nc;
  return make_piece(std::move(C), std::move(dd), P.y0);
}

// What is left of P outside region i's rows `rows` (the rest of i's rows hold P): the disjoint
// pieces P n {row 1 ok} n ... n {row t-1 ok} n {row t violated}, t = 1..k.
std::vector<Piece> outside(const ScaledRegions& S, const Facet& F, Piece P, int i,
                           const std::vector<int>& rows) {
  std::vector<Piece> out;
  P.outside_of.push_back(i);
  for (const int l : rows) {
    if (P.radius < 0) break;
    Piece beyond = cut(F, P, -S.A[i].row(l), -S.b[i](l));
    beyond.outside_of = P.outside_of;
    if (beyond.radius >= 0) out.push_back(std::move(beyond));
    P = cut(F, P, S.A[i].row(l), S.b[i](l));
    P.outside_of = beyond.outside_of;
  }
  return out;
}

// A row (region i, row f) opposite to a far facet's: the same hyperplane, the normal reversed.
struct Opposite {
  int i, f;
};

// The rows of all regions by hyperplane: buckets of kBucket in the offset and in the first normal
// component; a query looks in the neighbouring buckets too, then compares within kPlaneTol.
class PlaneIndex {
 public:
  explicit PlaneIndex(const ScaledRegions& S) : S_(S) {
    for (std::size_t r = 0; r < S.A.size(); ++r)
      for (Eigen::Index f = 0; f < S.A[r].rows(); ++f)
        map_[key(bucket(S.b[r](f)), bucket(S.A[r](f, 0)))].push_back(
            {static_cast<int>(r), static_cast<int>(f)});
  }
  // The rows opposite to row g of region j, of other regions.
  std::vector<Opposite> opposite_to(int j, int g) const {
    std::vector<Opposite> out;
    const long kb = bucket(-S_.b[j](g)), ka = bucket(-S_.A[j](g, 0));
    for (long db = -1; db <= 1; ++db)
      for (long da = -1; da <= 1; ++da) {
        const auto it = map_.find(key(kb + db, ka + da));
        if (it == map_.end()) continue;
        for (const Opposite& o : it->second)
          if (o.i != j && opposite(S_, o.i, o.f, j, g)) out.push_back(o);
      }
    std::sort(out.begin(), out.end(), [](const Opposite& a, const Opposite& b) {
      return std::make_pair(a.i, a.f) < std::make_pair(b.i, b.f);
    });
    return out;
  }

 private:
  static constexpr double kBucket = 1e-6;  // far above kPlaneTol: neighbours differ by one bucket
  static long bucket(double v) { return std::lround(v / kBucket); }
  static long key(long kb, long ka) { return kb * 4000003L + ka; }
  const ScaledRegions& S_;
  std::unordered_map<long, std::vector<Opposite>> map_;
};

// A near facet (region i, row f) that holds a piece of G.
struct Cover {
  int i, f;
};

// Near facets that hold G piece by piece (as where several regions across a facet meet it, not
// facet to facet): a region with the opposite row holding a piece's centre holds the part of the
// piece inside its rows; what is left of the piece outside them is split into disjoint convex
// pieces, each covered in turn. `across`: the rows opposite to G's. False when G is not covered
// in at most kMaxPieces pieces.
bool cover(const ScaledRegions& S, const RegionBoxes& boxes, const std::vector<Opposite>& across,
           const Facet& F, std::vector<Cover>& out, long& lps) {
  std::vector<Piece> work{make_piece(F.C, F.d, Eigen::VectorXd::Zero(F.C.cols()))};
  while (!work.empty()) {
    const Piece P = std::move(work.back());
    work.pop_back();
    if (P.radius < 0) continue;  // empty
    if (4.0 * static_cast<double>(F.xf.size()) * P.radius <= kHiddenWidth * F.distance)
      continue;  // a sliver of the cuts' rounding
    if (static_cast<int>(out.size()) >= kMaxPieces) return false;
    const Eigen::VectorXd xc = F.xf + F.N * P.y0;
    auto holds_centre = [&](const Opposite& o) {
      return (S.A[o.i] * xc - S.b[o.i]).maxCoeff() <= kCandidateReach &&
             std::find(P.outside_of.begin(), P.outside_of.end(), o.i) == P.outside_of.end();
    };
    const auto it = std::find_if(across.begin(), across.end(), holds_centre);
    if (it == across.end()) return false;
    out.push_back({it->i, it->f});
    for (Piece& q : outside(S, F, P, it->i, failing_rows(S, boxes, F, P, it->i, it->f, lps)))
      work.push_back(std::move(q));
  }
  return true;
}

// Whether regions i and j share no interior: opposite rows, or else an LP (the Chebyshev ball
// of their intersection is no larger than the tolerance).
bool disjoint(const ScaledRegions& S, const std::vector<Eigen::VectorXd>& centres, int i, int j,
              long& lps) {
  for (Eigen::Index k = 0; k < S.A[i].rows(); ++k)
    for (Eigen::Index l = 0; l < S.A[j].rows(); ++l)
      if (opposite(S, i, k, j, l)) return true;
  ++lps;
  Eigen::MatrixXd A(S.A[i].rows() + S.A[j].rows(), S.A[i].cols());
  Eigen::VectorXd b(A.rows());
  A << S.A[i], S.A[j];
  b << S.b[i], S.b[j];
  return chebyshev_ball(A, b, centres[i], kRadiusCap).radius <= kPlaneTol;
}

// One piece of a far facet (far region j, row g) held by the near facet (region i, row f).
struct Match {
  int j, g, i, f;
};

// (D): pieces of far facets of different regions held by the same near facet must come from
// regions that share no interior. Returns the far facets (j, g) that fail it.
std::vector<std::pair<int, int>> unseparated(const ScaledRegions& S,
                                             const std::vector<Eigen::VectorXd>& centres,
                                             std::vector<Match> m, long& lps) {
  std::sort(m.begin(), m.end(), [](const Match& a, const Match& b) {
    return std::make_pair(a.i, a.f) < std::make_pair(b.i, b.f);
  });
  std::vector<std::pair<int, int>> out;
  for (std::size_t a = 0; a < m.size();) {
    std::size_t e = a;
    while (e < m.size() && m[e].i == m[a].i && m[e].f == m[a].f) ++e;
    for (std::size_t u = a; u < e; ++u)
      for (std::size_t v = u + 1; v < e; ++v)
        if (m[u].j != m[v].j && !disjoint(S, centres, m[u].j, m[v].j, lps)) {
          out.emplace_back(m[u].j, m[u].g);
          out.emplace_back(m[v].j, m[v].g);
        }
    a = e;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The region holding the reference point x0 (its Chebyshev centre), or -1.
int reference_region(const ScaledRegions& S, const RegionBoxes& boxes, Eigen::VectorXd& x0) {
  const std::size_t nr = S.A.size();
  std::vector<int> order(nr);
  std::iota(order.begin(), order.end(), 0);
  // Widest boxes first: cheap stand-ins for the largest regions.
  auto width = [&](int r) { return (boxes.hi[r] - boxes.lo[r]).minCoeff(); };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return width(a) > width(b); });
  for (std::size_t t = 0; t < std::min<std::size_t>(nr, kReferenceTries); ++t) {
    const int r = order[t];
    const Ball ball = chebyshev_ball(S.A[r], S.b[r], 0.5 * (boxes.lo[r] + boxes.hi[r]), kRadiusCap);
    if (!(ball.radius > 2 * kPlaneTol)) continue;
    if (valid_reference(S, r, ball.center)) {
      x0 = ball.center;
      return r;
    }
  }
  return -1;
}

// Far facets of region r (rows x0 violates), each covered by near facets (F): the pieces into
// `matched`, the figures into `out` (far_facets, unmatched per cause, LPs).
// The bounding box of G (by LPs inside its hyperplane), grown by kCandidateReach; the region's
// box where an LP fails or G's rows are unknown (`known` false).
void facet_box(const RegionBoxes& boxes, const Facet& F, bool known, Eigen::VectorXd& lo,
               Eigen::VectorXd& hi) {
  lo = boxes.lo[F.region];
  hi = boxes.hi[F.region];
  if (!known || F.C.cols() == 0) return;
  const Eigen::VectorXd y0 = make_piece(F.C, F.d, Eigen::VectorXd::Zero(F.C.cols())).y0;
  for (Eigen::Index q = 0; q < lo.size(); ++q) {
    const Eigen::VectorXd c = F.N.row(q).transpose();
    const LpResult up = solve_lp(-c, F.C, F.d, y0), down = solve_lp(c, F.C, F.d, y0);
    if (up.status == LpStatus::Optimal)
      hi(q) = std::min(hi(q), F.xf(q) - up.value + kCandidateReach);
    if (down.status == LpStatus::Optimal)
      lo(q) = std::max(lo(q), F.xf(q) + down.value - kCandidateReach);
  }
}

void grow_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi, const Eigen::VectorXd& l,
              const Eigen::VectorXd& h) {
  if (lo.size() == 0) {
    lo = l;
    hi = h;
    return;
  }
  lo = lo.cwiseMin(l);
  hi = hi.cwiseMax(h);
}

void match_far_facets(const ScaledRegions& S, const RegionBoxes& boxes, const PlaneIndex& planes,
                      const Eigen::VectorXd& start, const Eigen::VectorXd& x0, int j,
                      std::vector<Match>& matched, OverlapProof& out) {
  const Eigen::VectorXd v = S.A[j] * x0 - S.b[j];
  for (Eigen::Index g = 0; g < v.size(); ++g) {
    if (v(g) < 0) continue;  // a near facet
    ++out.far_facets;
    Facet F;
    std::vector<Cover> c;
    F.distance = v(g);
    const bool known = facet_rows(S, j, static_cast<int>(g), start, F);
    const std::vector<Opposite> across = planes.opposite_to(j, static_cast<int>(g));
    if (known && cover(S, boxes, across, F, c, out.containment_lps)) {
      for (const Cover& k : c) matched.push_back({j, static_cast<int>(g), k.i, k.f});
      continue;
    }
    ++out.unmatched_far_facets;
    ++(across.empty() ? out.no_opposite : out.not_held);
    F.region = j;
    Eigen::VectorXd lo, hi;
    facet_box(boxes, F, known, lo, hi);
    out.unmatched_lo.resize(1);
    out.unmatched_hi.resize(1);
    grow_box(out.unmatched_lo[0], out.unmatched_hi[0], lo, hi);
  }
}

}  // namespace

OverlapProof prove_no_overlap(const ScaledRegions& S, const RegionBoxes& boxes,
                              const std::vector<Eigen::VectorXd>& centres, unsigned threads) {
  OverlapProof out;
  const std::size_t nr = S.A.size();
  out.unmatched.assign(nr, 1);
  out.unmatched_lo = boxes.lo;
  out.unmatched_hi = boxes.hi;
  Eigen::VectorXd x0;
  out.reference = reference_region(S, boxes, x0);
  if (out.reference < 0) {
    out.unmatched_regions = static_cast<long>(nr);
    return out;
  }
  const PlaneIndex planes(S);
  std::vector<std::vector<Match>> matched(nr);
  std::vector<OverlapProof> per(nr);
  parallel_for(
      nr,
      [&](std::size_t r) {
        match_far_facets(S, boxes, planes, centres[r], x0, static_cast<int>(r), matched[r], per[r]);
      },
      threads);
  std::vector<Match> all;
  for (std::size_t r = 0; r < nr; ++r) {
    out.far_facets += per[r].far_facets;
    out.containment_lps += per[r].containment_lps;
    out.no_opposite += per[r].no_opposite;
    out.not_held += per[r].not_held;
    out.unmatched_far_facets += per[r].unmatched_far_facets;
    out.unmatched[r] = per[r].unmatched_far_facets > 0;
    if (out.unmatched[r]) {
      out.unmatched_lo[r] = per[r].unmatched_lo[0];
      out.unmatched_hi[r] = per[r].unmatched_hi[0];
    }
    all.insert(all.end(), matched[r].begin(), matched[r].end());
  }
  for (const auto& [j, g] : unseparated(S, centres, std::move(all), out.containment_lps)) {
    (void)g;
    out.unmatched[static_cast<std::size_t>(j)] = 1;
    out.unmatched_lo[j] = boxes.lo[j];  // the facet's box is not kept: the region's
    out.unmatched_hi[j] = boxes.hi[j];
    ++out.unseparated;
    ++out.unmatched_far_facets;
  }
  for (std::size_t r = 0; r < nr; ++r) out.unmatched_regions += out.unmatched[r];
  out.complete = out.unmatched_far_facets == 0;
  return out;
}

}  // namespace empc::mpqp
