#include "tools/cli/bench_runtime_lean_qp.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace empc::cli::benchrt {

namespace {

// A Cholesky pivot of the working set's S below this fraction of its diagonal (plus one) means
// S is singular to working precision (the elimination's roundoff is about 1e-16 per term): the
// warm start is then not trusted and the dense QP solves (bench_runtime_lean_qp.hpp).
constexpr double kCholeskyPivotTol = 1e-14;

}  // namespace

LeanBlockedMpc::LeanBlockedMpc(expl::MpcKind kind, const expl::PointModel& model)
    : kind_(kind),
      model_(model),
      mpc_(expl::build_mpqp(kind, model, model.design)),
      qp_(mpc_.problem.H, mpc_.problem.A),
      theta_(mpc_.problem.p()),
      g_(mpc_.problem.n()),
      b_(mpc_.problem.m()) {
  const int expected = kind == expl::MpcKind::Fb ? 8 : 4;
  if (mpc_.problem.p() != expected)
    throw std::logic_error(std::string("LeanBlockedMpc: the ") + expl::to_string(kind) +
                           " MPC has " + std::to_string(mpc_.problem.p()) +
                           " parameters, expected " + std::to_string(expected));
  const mpqp::Problem& P = mpc_.problem;
  const int n = P.n(), m = P.m();
  warm_.reserve(static_cast<std::size_t>(n));
  res_.active.reserve(static_cast<std::size_t>(n));
  res_.z.resize(n);
  res_.lambda.resize(m);
  // Row-major copies, each row followed by its constant: [F f] and [B b], so forming g and b is
  // one pass of plain loops (Eigen's general products cost more in setup than in flops here).
  const auto rows = [](const Eigen::MatrixXd& M, const Eigen::VectorXd* tail) {
    std::vector<double> out;
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      for (Eigen::Index j = 0; j < M.cols(); ++j) out.push_back(M(i, j));
      if (tail) out.push_back((*tail)[i]);
    }
    return out;
  };
  const Eigen::MatrixXd Hinv = P.H.llt().solve(Eigen::MatrixXd::Identity(n, n));
  const Eigen::MatrixXd AHinv = P.A * Hinv;
  Ff_ = rows(P.F, &P.f);
  Bb_ = rows(P.B, &P.b);
  A_ = rows(P.A, nullptr);
  H_ = rows(P.H, nullptr);
  Hinv_ = rows(Hinv, nullptr);
  AHinv_ = rows(AHinv, nullptr);
  G_ = rows(AHinv * P.A.transpose(), nullptr);
  row_norm_.resize(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) row_norm_[static_cast<std::size_t>(i)] = P.A.row(i).norm();
  z_.resize(static_cast<std::size_t>(n));
  lam_.resize(static_cast<std::size_t>(n));
  S_.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  // One dense solve at theta = 0 sizes the dense QP's workspace now: where the warm starts stay
  // optimal for a while, the loop's first dense solve would otherwise be the one that allocates.
  g_ = P.f;
  b_ = P.b;
  (void)qp_.solve(g_, b_, warm_, ws_, res_);
}

// The KKT conditions of W = warm_ as the active set: z = z0 - H^-1 A_W' lambda with
// z0 = -H^-1 g, and A_W z = b_W, i.e. (A_W H^-1 A_W') lambda = A_W z0 - b_W. True (with res_
// filled in) when lambda >= 0 and A z <= b up to the dense QP's own feasibility tolerance. The
// working set came from the dense QP, so its rows are independent and the k x k matrix is
// positive definite; a pivot that says otherwise hands the step to the dense QP.
bool LeanBlockedMpc::warm_start_is_optimal() {
  const int n = static_cast<int>(z_.size()), m = static_cast<int>(row_norm_.size());
  const int k = static_cast<int>(warm_.size());
  const double* g = g_.data();
  const double* b = b_.data();
  double* z = z_.data();
  double* lam = lam_.data();
  double* S = S_.data();  // k x k, lower triangle, row stride n
  for (int i = 0; i < n; ++i) {
    const double* h = &Hinv_[static_cast<std::size_t>(i * n)];
    double s = 0.0;
    for (int j = 0; j < n; ++j) s += h[j] * g[j];
    z[i] = -s;
  }
  for (int i = 0; i < k; ++i) {
    const int wi = warm_[static_cast<std::size_t>(i)];
    const double* a = &A_[static_cast<std::size_t>(wi * n)];
    double s = -b[wi];
    for (int j = 0; j < n; ++j) s += a[j] * z[j];
    lam[i] = s;
    for (int j = 0; j <= i; ++j)
      S[i * n + j] = G_[static_cast<std::size_t>(wi * m + warm_[static_cast<std::size_t>(j)])];
  }
  // In-place Cholesky of S (k <= n), then the two triangular solves for lambda.
  for (int j = 0; j < k; ++j) {
    const double diag = S[j * n + j];
    double d = diag;
    for (int q = 0; q < j; ++q) d -= S[j * n + q] * S[j * n + q];
    if (!(d > kCholeskyPivotTol * (1.0 + diag))) return false;
    S[j * n + j] = std::sqrt(d);
    for (int i = j + 1; i < k; ++i) {
      double s = S[i * n + j];
      for (int q = 0; q < j; ++q) s -= S[i * n + q] * S[j * n + q];
      S[i * n + j] = s / S[j * n + j];
    }
  }
  for (int i = 0; i < k; ++i) {
    double s = lam[i];
    for (int q = 0; q < i; ++q) s -= S[i * n + q] * lam[q];
    lam[i] = s / S[i * n + i];
  }
  for (int i = k - 1; i >= 0; --i) {
    double s = lam[i];
    for (int q = i + 1; q < k; ++q) s -= S[q * n + i] * lam[q];
    lam[i] = s / S[i * n + i];
    if (!(lam[i] >= 0.0)) return false;  // a multiplier of the wrong sign (or NaN)
  }
  for (int i = 0; i < k; ++i) {
    const double* r = &AHinv_[static_cast<std::size_t>(warm_[static_cast<std::size_t>(i)] * n)];
    for (int j = 0; j < n; ++j) z[j] -= lam[i] * r[j];
  }
  // Every row, with the dense QP's test: a_i z - b_i <= tol (1 + |b_i| / |a_i|) |a_i|.
  const double tol = mpqp::QpOptions{}.feasibility_tol;
  for (int i = 0; i < m; ++i) {
    const double* a = &A_[static_cast<std::size_t>(i * n)];
    double s = -b[i];
    for (int j = 0; j < n; ++j) s += a[j] * z[j];
    if (s > tol * (row_norm_[static_cast<std::size_t>(i)] + std::abs(b[i]))) return false;
  }
  double objective = 0.0;
  for (int i = 0; i < n; ++i) {
    const double* h = &H_[static_cast<std::size_t>(i * n)];
    double s = 0.0;
    for (int j = 0; j < n; ++j) s += h[j] * z[j];
    objective += z[i] * (0.5 * s + g[i]);
    res_.z[i] = z[i];
  }
  res_.status = mpqp::QpStatus::Optimal;
  res_.lambda.setZero();
  for (int i = 0; i < k; ++i) res_.lambda[warm_[static_cast<std::size_t>(i)]] = lam[i];
  res_.active = warm_;
  res_.iterations = 0;
  res_.objective = objective;
  return true;
}

// g = f + F theta and b + B theta from the row-major copies.
void LeanBlockedMpc::form_g_and_b() {
  const int p = static_cast<int>(theta_.size());
  const double* th = theta_.data();
  const auto affine = [&](const std::vector<double>& M, Eigen::VectorXd& out) {
    const double* row = M.data();
    for (Eigen::Index i = 0; i < out.size(); ++i, row += p + 1) {
      double s = row[p];
      for (int j = 0; j < p; ++j) s += row[j] * th[j];
      out[i] = s;
    }
  };
  affine(Ff_, g_);
  affine(Bb_, b_);
}

bool LeanBlockedMpc::solve(Eigen::Vector2d& move) {
  form_g_and_b();
  const auto t0 = std::chrono::steady_clock::now();
  mpqp::QpStatus status = mpqp::QpStatus::Optimal;
  if (warm_start_is_optimal()) {
    ++warm_accepted_;
  } else {
    ++dense_solves_;
    status = qp_.solve(g_, b_, warm_, ws_, res_);
  }
  solve_ns_ =
      std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
  if (status != mpqp::QpStatus::Optimal) {
    warm_.clear();  // a failed step must not steer the next one (as expl::OnlineMpc)
    return false;
  }
  warm_ = res_.active;
  move = res_.z.head<2>();
  return true;
}

bool LeanBlockedMpc::fb_move(const Eigen::Vector2d& x, const Eigen::Vector2d& x_prev,
                             const Eigen::Vector2d& r, const Eigen::Vector2d& ubar_prev,
                             Eigen::Vector2d& move) {
  if (kind_ != expl::MpcKind::Fb) throw std::logic_error("LeanBlockedMpc::fb_move on an FF MPC");
  theta_.segment<2>(0) = x - x_prev;
  theta_.segment<2>(2) = x - r;
  theta_.segment<2>(4) = x_prev;
  theta_.segment<2>(6) = ubar_prev;
  return solve(move);
}

bool LeanBlockedMpc::ff_move(const Eigen::Vector2d& x_ff, const Eigen::Vector2d& r,
                             Eigen::Vector2d& move) {
  if (kind_ != expl::MpcKind::Ff) throw std::logic_error("LeanBlockedMpc::ff_move on an FB MPC");
  theta_.segment<2>(0) = x_ff - model_.x_ss;
  theta_.segment<2>(2) = r - model_.x_ss;
  return solve(move);
}

bool LeanBlockedMpc::move_at(const double* theta, Eigen::Vector2d& move) {
  theta_ = Eigen::Map<const Eigen::VectorXd>(theta, theta_.size());
  return solve(move);
}

}  // namespace empc::cli::benchrt
