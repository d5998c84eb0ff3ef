#include "mpqp/lp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

namespace {

// Dense kernels on matrices of at most MaxD columns live on the stack (no allocation per
// iteration); MaxD = Eigen::Dynamic for larger LPs.
template <int MaxD>
struct LpKernels {
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, MaxD, MaxD>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, MaxD, 1>;

  // The position in W (-1: none) of the multiplier below `most`: the most negative, or under
  // Bland's rule the one of the smallest row index.
  static int leaving(const Vec& lam, const std::vector<int>& W, double most, bool bland) {
    int leave = -1;
    for (int j = 0; j < static_cast<int>(lam.size()); ++j) {
      if (lam(j) < most) {
        if (bland) {
          if (leave < 0 || W[j] < W[leave]) leave = j;
        } else {
          most = lam(j);
          leave = j;
        }
      }
    }
    return leave;
  }

  // At a vertex (|W| = d): multipliers from A_W' lambda = -c; the row that leaves (-1: optimal)
  // and the edge leaving it, -A_W^-1 e_j.
  static int vertex_edge(const Eigen::MatrixXd& A, const Eigen::VectorXd& c,
                         const std::vector<int>& W, double most, bool bland, Vec& dir) {
    const int d = static_cast<int>(c.size());
    Mat AW(d, d);
    for (int j = 0; j < d; ++j) AW.row(j) = A.row(W[j]);
    const Eigen::PartialPivLU<Mat> lu(AW);
    const Mat AWt_sq = AW.transpose();
    const Vec lam = -(Eigen::PartialPivLU<Mat>(AWt_sq).solve(Vec(c)));
    const int leave = leaving(lam, W, most, bland);
    if (leave < 0) return leave;
    Vec e = Vec::Zero(d);
    e(leave) = -1.0;
    dir = lu.solve(e);
    return leave;
  }

  // Below a vertex (0 < |W| < d): the steepest descent direction -c projected onto the null
  // space of A_W, with Q'c (qtc) kept for the multipliers.
  static void null_space_direction(const Eigen::MatrixXd& A, const Eigen::VectorXd& c,
                                   const std::vector<int>& W, Mat& AWt,
                                   Eigen::HouseholderQR<Mat>& qr, Vec& qtc, Vec& dir) {
    const int d = static_cast<int>(c.size()), k = static_cast<int>(W.size());
    AWt.resize(d, k);
    for (int j = 0; j < k; ++j) AWt.col(j) = A.row(W[j]).transpose();
    qr.compute(AWt);
    // Q'c by the reflectors (Q itself is never formed): its tail is the null-space part.
    qtc = c;
    qtc.applyOnTheLeft(qr.householderQ().transpose());
    Vec y = qtc;
    y.head(k).setZero();
    y.applyOnTheLeft(qr.householderQ());
    dir = -y;
  }

  // The ratio test along dir from x: the row outside the working set that is reached first (-1:
  // none, unbounded) and the step t to it.
  static int entering(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& x,
                      const Vec& dir, const std::vector<char>& inW, bool bland, Eigen::VectorXd& Ad,
                      Eigen::VectorXd& slack, double& best_t) {
    Ad.noalias() = A * dir;
    slack = b - A * x;
    int enter = -1;
    best_t = std::numeric_limits<double>::infinity();
    double best_ad = 0.0;
    const double piv = tol::kLpPivot * dir.norm();
    for (int i = 0; i < static_cast<int>(A.rows()); ++i) {
      if (inW[i] || Ad(i) <= piv) continue;
      const double t = std::max(0.0, slack(i)) / Ad(i);
      const bool better = bland ? (t < best_t - tol::kRoundoff)
                                : (t < best_t - tol::kRoundoff ||
                                   (t <= best_t + tol::kRoundoff && Ad(i) > best_ad));
      if (better) {
        best_t = t;
        best_ad = Ad(i);
        enter = i;
      }
    }
    return enter;
  }
};

template <int MaxD>
LpResult solve_lp_impl(const Eigen::VectorXd& c, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                       const Eigen::VectorXd& x0, const LpOptions& opt) {
  using K = LpKernels<MaxD>;
  using Mat = typename K::Mat;
  using Vec = typename K::Vec;
  const int d = static_cast<int>(c.size());
  const int m = static_cast<int>(A.rows());
  LpResult res;
  res.x = x0;
  std::vector<int> W = opt.warm;
  std::vector<char> inW(static_cast<std::size_t>(m), 0);
  for (int i : W) inW[i] = 1;
  const double cnorm = std::max(1.0, c.norm());
  const int max_iter = 50 * (m + d) + 100;
  // After many iterations without progress we switch to Bland's smallest-index rules, which
  // cannot cycle on degenerate vertices.
  const int bland_after = 10 * (m + d) + 20;
  Vec dir(d);
  Eigen::VectorXd Ad(m), slack(m);
  bool converged = false;
  Mat AWt;
  Vec qtc(d);
  Eigen::HouseholderQR<Mat> qr;
  auto finish = [&](LpStatus status) {
    res.status = status;
    res.active = W;
    res.value = c.dot(res.x);
    return res;
  };
  for (int it = 0; it < max_iter && !converged; ++it) {
    if (c.dot(res.x) <= opt.stop_value) return finish(LpStatus::Stopped);
    const bool bland = it > bland_after;
    const int k = static_cast<int>(W.size());
    int leave_vertex = -1;  // at a vertex: the row dropped, whose edge `dir` follows
    if (k == d) {
      leave_vertex = K::vertex_edge(A, c, W, -opt.tol * cnorm, bland, dir);
      if (leave_vertex < 0) {
        converged = true;
        break;
      }
      inW[W[leave_vertex]] = 0;
      W.erase(W.begin() + leave_vertex);
    } else if (k == 0) {
      dir = -c;
    } else {
      K::null_space_direction(A, c, W, AWt, qr, qtc, dir);
    }
    if (leave_vertex >= 0 || dir.norm() > tol::kLpPivot * cnorm) {
      double best_t = 0.0;
      const int enter = K::entering(A, b, res.x, dir, inW, bland, Ad, slack, best_t);
      if (enter < 0) return finish(LpStatus::Unbounded);
      res.x += best_t * dir;
      W.push_back(enter);
      inW[enter] = 1;
      continue;
    }
    // Stationary on the working set: c = -A_W' lambda; optimal when lambda >= 0.
    if (k == 0) {
      converged = true;
      break;
    }
    const Vec rhs = -qtc.head(k);
    const Vec lam =
        qr.matrixQR().topLeftCorner(k, k).template triangularView<Eigen::Upper>().solve(rhs);
    const int leave = K::leaving(lam, W, -opt.tol * cnorm, bland);
    if (leave < 0) {
      converged = true;
      break;
    }
    inW[W[leave]] = 0;
    W.erase(W.begin() + leave);
  }
  return finish(converged ? LpStatus::Optimal : LpStatus::IterationLimit);
}

}  // namespace

LpResult solve_lp(const Eigen::VectorXd& c, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                  const Eigen::VectorXd& x0, const LpOptions& opt) {
  if (c.size() <= 12) return solve_lp_impl<12>(c, A, b, x0, opt);
  return solve_lp_impl<Eigen::Dynamic>(c, A, b, x0, opt);
}

namespace {

// The largest radius, up to `cap`, of a ball at x inside {A x <= b} (unit rows): the least slack.
double held_radius(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& x,
                   double cap) {
  return std::min(cap, (b - A * x).minCoeff());
}

// max r s.t. A x + r <= b, r <= cap, from the point (x, r) (which must satisfy it).
Ball chebyshev_lp(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& x,
                  double r, double cap) {
  const int d = static_cast<int>(A.cols());
  const int m = static_cast<int>(A.rows());
  Eigen::MatrixXd Ar(m + 1, d + 1);
  Eigen::VectorXd br(m + 1);
  Ar.topLeftCorner(m, d) = A;
  Ar.col(d).head(m).setOnes();
  Ar.row(m).setZero();
  Ar(m, d) = 1.0;
  br.head(m) = b;
  br(m) = cap;
  Eigen::VectorXd x0(d + 1);
  x0.head(d) = x;
  x0(d) = r;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(d + 1);
  c(d) = -1.0;
  const LpResult lp = solve_lp(c, Ar, br, x0);
  Ball ball;
  ball.center = lp.x.head(d);
  ball.radius = lp.x(d);
  const double held = held_radius(A, b, ball.center, cap);
  ball.held = lp.status == LpStatus::Optimal && held >= ball.radius - tol::kBallHeld;
  if (!ball.held) ball.radius = held;
  return ball;
}

}  // namespace

Ball chebyshev_ball(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& hint,
                    double radius_cap) {
  const Ball first = chebyshev_lp(A, b, hint, held_radius(A, b, hint, radius_cap), radius_cap);
  if (first.held) return first;
  // The steps lost feasibility (a nearly singular working set): once more from the point the
  // first run reached, with the radius it holds; it starts feasible and near the optimum.
  const Ball second = chebyshev_lp(A, b, first.center, first.radius, radius_cap);
  return second.held || second.radius > first.radius ? second : first;
}

bool normalize_rows(Eigen::MatrixXd& A, Eigen::VectorXd& b, std::vector<int>& tags,
                    double zero_tol) {
  int keep = 0;
  bool feasible = true;
  for (int i = 0; i < A.rows(); ++i) {
    const double nrm = A.row(i).norm();
    if (nrm < zero_tol) {
      if (b(i) < -zero_tol) feasible = false;
      continue;
    }
    A.row(keep) = A.row(i) / nrm;
    b(keep) = b(i) / nrm;
    tags[static_cast<std::size_t>(keep)] = tags[static_cast<std::size_t>(i)];
    ++keep;
  }
  A.conservativeResize(keep, Eigen::NoChange);
  b.conservativeResize(keep);
  tags.resize(static_cast<std::size_t>(keep));
  return feasible;
}

}  // namespace empc::mpqp
