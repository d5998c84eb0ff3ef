#include "mpqp/slice.hpp"

#include <cmath>

#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

namespace {

using Pt = Eigen::Vector2d;

// Sutherland-Hodgman: the part of a convex polygon with a.x <= b.
std::vector<Pt> clip(const std::vector<Pt>& poly, const Pt& a, double b) {
  std::vector<Pt> out;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Pt& P = poly[i];
    const Pt& Q = poly[(i + 1) % n];
    const double fp = a.dot(P) - b, fq = a.dot(Q) - b;
    if (fp <= 0) out.push_back(P);
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) out.push_back(P + (fp / (fp - fq)) * (Q - P));
  }
  return out;
}

double area(const std::vector<Pt>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Pt& P = poly[i];
    const Pt& Q = poly[(i + 1) % poly.size()];
    a += P.x() * Q.y() - Q.x() * P.y();
  }
  return 0.5 * a;
}

}  // namespace

std::vector<SlicePolygon> slice_partition(const Partition& part, const Eigen::VectorXd& theta,
                                          int ax, int ay, double min_area_fraction) {
  const double x0 = part.theta_lb(ax), x1 = part.theta_ub(ax);
  const double y0 = part.theta_lb(ay), y1 = part.theta_ub(ay);
  const double box_area = (x1 - x0) * (y1 - y0);
  std::vector<SlicePolygon> out;
  for (std::size_t r = 0; r < part.regions.size(); ++r) {
    const Region& R = part.regions[r];
    std::vector<Pt> poly{Pt(x0, y0), Pt(x1, y0), Pt(x1, y1), Pt(x0, y1)};
    Eigen::VectorXd th = theta;
    th(ax) = 0.0;
    th(ay) = 0.0;
    for (Eigen::Index i = 0; i < R.Ath.rows() && !poly.empty(); ++i) {
      const Pt a(R.Ath(i, ax), R.Ath(i, ay));
      const double b = R.bth(i) - R.Ath.row(i).dot(th);
      if (a.norm() < tol::kSliceZeroRow) {
        if (b < 0) poly.clear();  // the plane misses the region
        continue;
      }
      poly = clip(poly, a, b);
    }
    if (poly.size() < 3) continue;
    const double A = area(poly);
    if (!(A > min_area_fraction * box_area)) continue;
    SlicePolygon sp;
    sp.region = static_cast<int>(r);
    sp.area = A;
    for (const Pt& P : poly) {
      sp.x.push_back(P.x());
      sp.y.push_back(P.y());
    }
    out.push_back(std::move(sp));
  }
  return out;
}

}  // namespace empc::mpqp
