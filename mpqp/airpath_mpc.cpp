#include "mpqp/airpath_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "common/error.hpp"
#include "mpqp/dare.hpp"

namespace empc::mpqp {
namespace {

void require(bool ok, const AirpathMpc& mpc, const std::string& field, const std::string& what) {
  if (!ok)
    throw InputError((mpc.name.empty() ? std::string("airpath MPC") : mpc.name) + ": key '" +
                     field + "': expected " + what);
}

void validate_airpath(const AirpathMpc& mpc) {
  require(mpc.N >= 1, mpc, "N", "a horizon of at least 1 step");
  require(!mpc.starts.empty() && mpc.starts[0] == 0, mpc, "starts", "a first block at step 0");
  for (std::size_t b = 1; b < mpc.starts.size(); ++b)
    require(mpc.starts[b] > mpc.starts[b - 1] && mpc.starts[b] < mpc.N, mpc, "starts",
            "ascending block starts below N");
  require(
      mpc.C.cols() == 2 && mpc.d.size() == mpc.C.rows() && mpc.slack_scale.size() == mpc.C.rows(),
      mpc, "C", "rows of 2 with one d and one slack_scale entry each");
  require(mpc.hard.size() == mpc.state_steps.size(), mpc, "hard", "one flag per state step");
  for (std::size_t s = 0; s < mpc.state_steps.size(); ++s)
    require(mpc.state_steps[s] >= 1 && mpc.state_steps[s] <= mpc.N &&
                (s == 0 || mpc.state_steps[s] > mpc.state_steps[s - 1]),
            mpc, "state_steps", "ascending steps in 1..N");
  require(mpc.theta_lb.size() == 8 && mpc.theta_ub.size() == 8, mpc, "theta_lb",
          "8 entries in theta_lb and theta_ub");
}

// The rows and cost of the condensed problem, built step by step.
struct Condenser {
  int n, p = 8;
  Problem pb;
  std::vector<Eigen::RowVectorXd> A, B;
  std::vector<double> b;

  explicit Condenser(int n_) : n(n_) {
    pb.H = Eigen::MatrixXd::Zero(n, n);
    pb.F = Eigen::MatrixXd::Zero(n, p);
    pb.f = Eigen::VectorXd::Zero(n);
  }
  void add_row(const Eigen::RowVectorXd& a, double rhs, const Eigen::RowVectorXd& Bt) {
    A.push_back(a);
    b.push_back(rhs);
    B.push_back(Bt);
  }
  // 1/2 ||.||^2 convention: the weights are doubled.
  void add_cost(const Eigen::MatrixXd& Sz, const Eigen::MatrixXd& Tt, const Eigen::MatrixXd& W) {
    pb.H += 2.0 * Sz.transpose() * W * Sz;
    pb.F += 2.0 * Sz.transpose() * W * Tt;
  }
  // Input limits at block `bidx`: u_prev + the moves so far within [u_min, u_max] (hard).
  void add_input_limits(const AirpathMpc& mpc, int bidx) {
    Eigen::MatrixXd Su = Eigen::MatrixXd::Zero(2, n);
    for (int l = 0; l <= bidx; ++l) Su.block(0, 2 * l, 2, 2).setIdentity();
    for (int r = 0; r < 2; ++r) {
      Eigen::RowVectorXd Bt = Eigen::RowVectorXd::Zero(p);
      Bt(6 + r) = -1.0;  // u_prev + Su z <= u_max  ->  Su z <= u_max - u_prev
      add_row(Su.row(r), mpc.u_max(r), Bt);
      add_row(-Su.row(r), -mpc.u_min(r), -Bt);
    }
  }
  // C x <= d (+ slack_scale eps) with x = Tx theta + Sx z.
  void add_state_limits(const AirpathMpc& mpc, const Eigen::MatrixXd& Tx, const Eigen::MatrixXd& Sx,
                        bool hard) {
    for (Eigen::Index i = 0; i < mpc.C.rows(); ++i) {
      Eigen::RowVectorXd a = mpc.C.row(i) * Sx;
      a(n - 1) = hard ? 0.0 : -mpc.slack_scale(i);
      add_row(a, mpc.d(i), -mpc.C.row(i) * Tx);
    }
  }
  Problem finish(const AirpathMpc& mpc) {
    Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(n);
    a(n - 1) = -1.0;  // eps >= 0
    add_row(a, 0.0, Eigen::RowVectorXd::Zero(p));
    pb.H(n - 1, n - 1) += 2.0 * mpc.mu;
    pb.H = 0.5 * (pb.H + pb.H.transpose());
    const int m = static_cast<int>(A.size());
    pb.A.resize(m, n);
    pb.B.resize(m, p);
    pb.b.resize(m);
    for (int i = 0; i < m; ++i) {
      pb.A.row(i) = A[i];
      pb.B.row(i) = B[i];
      pb.b(i) = b[i];
    }
    pb.theta_lb = mpc.theta_lb;
    pb.theta_ub = mpc.theta_ub;
    pb.name = mpc.name;
    return std::move(pb);
  }
};

}  // namespace

Problem condense_airpath(const AirpathMpc& mpc) {
  validate_airpath(mpc);
  const int blocks = static_cast<int>(mpc.starts.size());
  Condenser c(2 * blocks + 1);
  const int n = c.n, p = c.p;
  // Augmented state w = [dx, e]: w+ = Aa w + Ba du; terminal weight from its DARE.
  Eigen::Matrix4d Aa = Eigen::Matrix4d::Zero();
  Aa.topLeftCorner(2, 2) = mpc.A;
  Aa.bottomLeftCorner(2, 2) = mpc.A;
  Aa.bottomRightCorner(2, 2) = Eigen::Matrix2d::Identity();
  Eigen::Matrix<double, 4, 2> Ba;
  Ba << mpc.B, mpc.B;
  Eigen::Matrix4d Qa = Eigen::Matrix4d::Zero();
  Qa.bottomRightCorner(2, 2) = mpc.qe.asDiagonal();
  const Eigen::MatrixXd R = mpc.r.asDiagonal();
  const Eigen::MatrixXd Pterm = riccati_fixed_point(Aa, Ba, Qa, R);
  // w_j = Tw theta + Sw z and x_j = Tx theta + Sx z, by simulation of the maps.
  Eigen::MatrixXd Tw = Eigen::MatrixXd::Zero(4, p), Sw = Eigen::MatrixXd::Zero(4, n);
  Tw.block(0, 0, 4, 4).setIdentity();  // w_0 = [dx_k, e_k]
  Eigen::MatrixXd Tx = Eigen::MatrixXd::Zero(2, p), Sx = Eigen::MatrixXd::Zero(2, n);
  Tx.block(0, 4, 2, 2).setIdentity();  // x_0 = x_prev + dx_k
  Tx.block(0, 0, 2, 2) += Eigen::Matrix2d::Identity();
  for (int j = 0; j < mpc.N; ++j) {
    Eigen::MatrixXd Du = Eigen::MatrixXd::Zero(2, n);  // du_j: the block's move at its start
    const auto it = std::find(mpc.starts.begin(), mpc.starts.end(), j);
    if (it != mpc.starts.end()) {
      const int bidx = static_cast<int>(it - mpc.starts.begin());
      Du.block(0, 2 * bidx, 2, 2).setIdentity();
      c.add_cost(Du, Eigen::MatrixXd::Zero(2, p), R);
      c.add_input_limits(mpc, bidx);
    }
    Tw = Aa * Tw;
    Sw = Aa * Sw + Ba * Du;
    Tx += Tw.topRows(2);
    Sx += Sw.topRows(2);
    c.add_cost(Sw, Tw, j == mpc.N - 1 ? Pterm : Eigen::MatrixXd(Qa));
    const auto st = std::find(mpc.state_steps.begin(), mpc.state_steps.end(), j + 1);
    if (st != mpc.state_steps.end())
      c.add_state_limits(mpc, Tx, Sx,
                         mpc.hard[static_cast<std::size_t>(st - mpc.state_steps.begin())]);
  }
  return c.finish(mpc);
}

namespace {

// k distinct values of lo..hi, ascending.
std::vector<int> pick_sorted(std::mt19937_64& rng, int lo, int hi, int k) {
  std::vector<int> all;
  for (int v = lo; v <= hi; ++v) all.push_back(v);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(static_cast<std::size_t>(std::min<int>(k, static_cast<int>(all.size()))));
  std::sort(all.begin(), all.end());
  return all;
}

// The limits: a box on x, a smoke-like row x_egr <= a - b p_im with a near-parallel sibling, and
// a row nearly parallel to x_egr <= x_max.
void random_limits(std::mt19937_64& rng, AirpathMpc& mpc) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto logu = [&](double lo, double hi) { return std::pow(10.0, lo + (hi - lo) * uni(rng)); };
  const double slope = 0.05 + 0.15 * uni(rng), at2 = 0.3 + 0.1 * uni(rng);
  const double rel = logu(-6, -2), shift = (uni(rng) < 0.5 ? -1 : 1) * logu(-6, -3);
  const double tilt = logu(-5, -2);
  mpc.C.resize(7, 2);
  mpc.d.resize(7);
  mpc.C << 1, 0, -1, 0, 0, 1, 0, -1, slope, 1, slope * (1 + rel), 1, tilt, 1;
  const double xhi0 = 2.9 + 0.2 * uni(rng), xlo0 = 0.85 + 0.1 * uni(rng),
               xhi1 = 0.47 + 0.06 * uni(rng);
  mpc.d << xhi0, -xlo0, xhi1, 0.0, at2 + 2 * slope, at2 + 2 * slope * (1 + rel) + shift,
      xhi1 + 1.5 * tilt;
  mpc.slack_scale.resize(7);
  for (int i = 0; i < 7; ++i) mpc.slack_scale(i) = logu(-0.3, 0.3);
}

}  // namespace

AirpathMpc random_airpath(std::uint64_t seed, const RandomAirpathOptions& o) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> g;
  auto logu = [&](double lo, double hi) { return std::pow(10.0, lo + (hi - lo) * uni(rng)); };
  auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  AirpathMpc mpc;
  Eigen::Matrix2d M;
  M << g(rng), g(rng), g(rng), g(rng);
  const double rho = Eigen::EigenSolver<Eigen::Matrix2d>(M).eigenvalues().cwiseAbs().maxCoeff();
  mpc.A = M * ((0.5 + 0.47 * uni(rng)) / rho);
  mpc.B << 0.005 * g(rng), 0.005 * g(rng), 0.002 * g(rng), 0.002 * g(rng);
  mpc.qe << logu(0, 3), logu(0, 3);
  mpc.r << logu(-4, -1), logu(-4, -1);
  mpc.mu = logu(3, 6);
  mpc.N = pick(o.min_horizon, o.max_horizon);
  const int blocks = pick(o.min_blocks, o.max_blocks);
  mpc.starts = pick_sorted(rng, 1, mpc.N - 1, blocks - 1);
  mpc.starts.insert(mpc.starts.begin(), 0);
  mpc.u_min << 0, 0;
  mpc.u_max << 100, 100;
  random_limits(rng, mpc);
  mpc.state_steps = pick_sorted(rng, 1, mpc.N, pick(1, o.max_state_steps));
  for (std::size_t s = 0; s < mpc.state_steps.size(); ++s)
    mpc.hard.push_back(uni(rng) < o.hard_probability);
  mpc.theta_lb.resize(8);
  mpc.theta_ub.resize(8);
  mpc.theta_lb << -0.05, -0.01, -0.5, -0.1, 1.0, 0.02, 0.0, 0.0;
  mpc.theta_ub << 0.05, 0.01, 0.5, 0.1, 2.8, 0.45, 100.0, 100.0;
  mpc.name = "random airpath seed=" + std::to_string(seed) + " blocks=" + std::to_string(blocks) +
             " N=" + std::to_string(mpc.N);
  return mpc;
}

}  // namespace empc::mpqp
