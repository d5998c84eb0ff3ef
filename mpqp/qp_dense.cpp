// Dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983) for
//   min 1/2 z'Hz + g'z  s.t.  A z <= b.
// It starts at the unconstrained minimizer -H^-1 g (or at the equality-constrained minimizer of a
// warm-start working set) and keeps a dual-feasible pair (x, lambda >= 0) that minimizes the
// objective subject to the working set as equalities. Each iteration picks the most violated row
// p and raises its multiplier along the direction that keeps the working set satisfied: a "full"
// step makes row p hold and adds it, a "partial" step drops the working-set row whose multiplier
// reaches zero first. The dual objective grows monotonically, so the method ends at the optimum
// or proves infeasibility (row p's normal lies in the span of the working set's and no multiplier
// can absorb it: Farkas).
#include "mpqp/qp_dense.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mpqp/qp_factor.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

const char* to_string(QpStatus s) {
  switch (s) {
    case QpStatus::Optimal:
      return "optimal";
    case QpStatus::Infeasible:
      return "infeasible";
    case QpStatus::IterationLimit:
      return "iteration limit";
    case QpStatus::NumericalError:
      return "numerical error";
  }
  return "unknown";
}

struct DenseQp::Impl {
  int n = 0, m = 0;
  Eigen::MatrixXd H;
  Eigen::MatrixXd J0;        // L^-T with H = L L'
  Eigen::MatrixXd A;         // rows scaled to unit norm (zero rows stay zero), m x n
  Eigen::MatrixXd At;        // A' (n x m): a row's normal is a contiguous column
  Eigen::VectorXd row_norm;  // ||a_i|| of the rows as given
};

DenseQp::DenseQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A) {
  if (H.rows() != H.cols() || H.rows() == 0)
    throw std::invalid_argument("DenseQp: H must be square and non-empty, got " +
                                std::to_string(H.rows()) + " x " + std::to_string(H.cols()));
  if (A.cols() != H.rows() && A.rows() > 0)
    throw std::invalid_argument("DenseQp: A has " + std::to_string(A.cols()) +
                                " columns, expected " + std::to_string(H.rows()));
  auto impl = std::make_shared<Impl>();
  impl->n = static_cast<int>(H.rows());
  impl->m = static_cast<int>(A.rows());
  impl->H = H;
  const Eigen::LLT<Eigen::MatrixXd> llt(H);
  if (llt.info() != Eigen::Success || !H.allFinite())
    throw std::invalid_argument("DenseQp: H is not symmetric positive definite");
  impl->J0 = llt.matrixU().solve(Eigen::MatrixXd::Identity(impl->n, impl->n));
  impl->A = A.rows() > 0 ? A : Eigen::MatrixXd(0, impl->n);
  impl->row_norm = impl->A.rowwise().norm();
  for (int i = 0; i < impl->m; ++i)
    if (impl->row_norm[i] > 0.0) impl->A.row(i) /= impl->row_norm[i];
  impl->At = impl->A.transpose();
  impl_ = std::move(impl);
}

int DenseQp::n() const {
  return impl_->n;
}
int DenseQp::m() const {
  return impl_->m;
}

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

namespace detail {

// One solve's state and workspace. Its vectors keep their storage from solve to solve of the
// same size, and run() writes into the caller's result, so a solve allocates nothing once both
// have been used at this size (solve() below keeps one per thread; QpWorkspace holds one).
class GoldfarbIdnani {
 public:
  void run(const DenseQp::Impl& P, const QpOptions& opt, const Eigen::VectorXd& g,
           const Eigen::VectorXd& b, const std::vector<int>& warm, QpResult& out);

 private:
  bool start(const Eigen::VectorXd& g, const Eigen::VectorXd& b, const std::vector<int>& warm);
  void add_row(int i);
  void drop_position(int k);
  void equality_minimizer();
  bool drop_negative_multipliers();
  int most_violated();
  QpStatus raise(int p);
  void finish(QpStatus status, const Eigen::VectorXd& g, QpResult& out);

  const DenseQp::Impl& P() const { return *P_; }
  const QpOptions& opt() const { return *opt_; }

  const DenseQp::Impl* P_ = nullptr;
  const QpOptions* opt_ = nullptr;
  detail::ActiveFactor F_;
  Eigen::VectorXd bn_;      // b scaled like A's rows
  Eigen::VectorXd x0_, x_;  // unconstrained and current minimizer
  Eigen::VectorXd lam_;     // multipliers of the working set, by position (first q used)
  Eigen::VectorXd r_, rhs_, shift_, viol_;  // r_, rhs_: n entries, first q used
  Eigen::VectorXd Hx_;                      // H x for the objective
  std::vector<int> W_;                      // working set: row indices by position
  std::vector<char> in_W_;                  // by row
  int iterations_ = 0;
};

void GoldfarbIdnani::add_row(int i) {
  F_.append();
  W_.push_back(i);
  in_W_[i] = 1;
}

void GoldfarbIdnani::drop_position(int k) {
  const int q = F_.size();
  in_W_[W_[k]] = 0;
  W_.erase(W_.begin() + k);
  for (int j = k; j < q - 1; ++j) lam_[j] = lam_[j + 1];
  F_.remove(k);
}

// x and lambda from scratch for the current working set (no accumulated step errors).
void GoldfarbIdnani::equality_minimizer() {
  const int q = F_.size();
  for (int j = 0; j < q; ++j) rhs_[j] = P().At.col(W_[j]).dot(x0_) - bn_[W_[j]];
  F_.equality_solution(rhs_, lam_, shift_);
  x_ = x0_;
  if (q > 0) x_ -= shift_;
}

// After a fresh equality solve: a negative multiplier means the row should not be in the working
// set (a wrong warm start, or rounding). Drops the most negative one; returns whether it did.
bool GoldfarbIdnani::drop_negative_multipliers() {
  const int q = F_.size();
  if (q == 0) return false;
  const auto lam = lam_.head(q);
  const double neg = tol::kDualNegative * (1.0 + lam.cwiseAbs().maxCoeff());
  Eigen::Index k = 0;
  if (lam.minCoeff(&k) >= -neg) {
    for (int j = 0; j < q; ++j) lam_[j] = std::max(lam_[j], 0.0);
    return false;
  }
  drop_position(static_cast<int>(k));
  return true;
}

bool GoldfarbIdnani::start(const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                           const std::vector<int>& warm) {
  const int n = P().n, m = P().m;
  bn_.resize(m);
  r_.resize(n);
  rhs_.resize(n);
  shift_.resize(n);
  x0_.noalias() = P().J0.transpose() * g;
  x_.noalias() = P().J0 * x0_;  // -(J0 x0) in one expression makes Eigen allocate a temporary
  x_ = -x_;
  x0_ = x_;
  lam_.setZero(n);
  in_W_.assign(m, 0);
  W_.clear();
  W_.reserve(n);
  F_.reset(P().J0);
  for (int i = 0; i < m; ++i) {
    if (P().row_norm[i] > 0.0) {
      bn_[i] = b[i] / P().row_norm[i];
    } else {
      bn_[i] = b[i];
      if (b[i] < -opt().feasibility_tol) return false;  // 0 <= b_i cannot hold
    }
  }
  for (int i : warm) {
    if (i < 0 || i >= m)
      throw std::out_of_range("DenseQp::solve: warm-start row " + std::to_string(i) +
                              " outside 0.." + std::to_string(m - 1));
    if (in_W_[i] || P().row_norm[i] == 0.0 || F_.size() == n) continue;
    const double length = F_.project(P().At.col(i));
    if (F_.outside() <= opt().dependence_tol * length) continue;  // depends on rows already in
    add_row(i);
  }
  if (F_.size() > 0) {
    equality_minimizer();
    while (drop_negative_multipliers()) {
      ++iterations_;
      equality_minimizer();
    }
  }
  return true;
}

int GoldfarbIdnani::most_violated() {
  viol_.noalias() = P().A * x_;
  int p = -1;
  double worst = opt().feasibility_tol;
  for (int i = 0; i < P().m; ++i) {
    if (in_W_[i] || P().row_norm[i] == 0.0) continue;
    const double v = (viol_[i] - bn_[i]) / (1.0 + std::abs(bn_[i]));
    if (v > worst) {
      worst = v;
      p = i;
    }
  }
  return p;
}

// Raises row p's multiplier until p holds (and joins the working set) or infeasibility shows.
QpStatus GoldfarbIdnani::raise(int p) {
  const auto a = P().At.col(p);
  double lam_p = 0.0;
  for (;;) {
    if (++iterations_ > opt().max_iterations) return QpStatus::IterationLimit;
    const int q = F_.size();
    const double length = F_.project(a);
    const double h = F_.outside();
    const bool moves = h > opt().dependence_tol * length;
    F_.dual_direction(r_);
    // Partial step: the first working-set multiplier that the dual direction drives to zero.
    int k = -1;
    double t1 = kInf;
    const double rtol =
        tol::kDualDirection * (1.0 + (q > 0 ? r_.head(q).cwiseAbs().maxCoeff() : 0.0));
    for (int j = 0; j < q; ++j) {
      if (r_[j] > rtol) {
        const double t = std::max(lam_[j], 0.0) / r_[j];
        if (t < t1) {
          t1 = t;
          k = j;
        }
      }
    }
    // Full step: the step that makes row p hold with equality.
    const double t2 = moves ? std::max(a.dot(x_) - bn_[p], 0.0) / (h * h) : kInf;
    if (!moves && k < 0) return QpStatus::Infeasible;
    const double t = std::min(t1, t2);
    lam_.head(q) -= t * r_.head(q);
    lam_p += t;
    if (moves) x_.noalias() -= (t * h) * F_.column(q);
    if (t2 <= t1) {
      add_row(p);
      lam_[q] = lam_p;
      return QpStatus::Optimal;
    }
    lam_[k] = 0.0;
    drop_position(k);
  }
}

// Into `out`'s storage (same sizes as last time: no allocation).
void GoldfarbIdnani::finish(QpStatus status, const Eigen::VectorXd& g, QpResult& out) {
  out.status = status;
  out.z = x_;
  out.lambda.setZero(P().m);
  if (out.active.capacity() < static_cast<std::size_t>(P().n))
    out.active.reserve(static_cast<std::size_t>(P().n));
  out.active = W_;
  for (int j = 0; j < static_cast<int>(W_.size()); ++j)
    out.lambda[W_[j]] = lam_[j] / P().row_norm[W_[j]];
  Hx_.noalias() = P().H * x_;
  out.objective = 0.5 * x_.dot(Hx_) + g.dot(x_);
  out.iterations = iterations_;
}

void GoldfarbIdnani::run(const DenseQp::Impl& P, const QpOptions& opt, const Eigen::VectorXd& g,
                         const Eigen::VectorXd& b, const std::vector<int>& warm, QpResult& out) {
  P_ = &P;
  opt_ = &opt;
  iterations_ = 0;
  if (!start(g, b, warm)) return finish(QpStatus::Infeasible, g, out);
  // Iterate until no row is violated at a freshly recomputed (x, lambda); the recomputation
  // removes the drift that the step updates accumulate.
  bool fresh = true;  // start() left x, lambda as the working set's equality minimizer
  int refreshes = 0;
  for (;;) {
    const int p = most_violated();
    if (p < 0) {
      if (fresh || refreshes >= 3) break;
      ++refreshes;
      fresh = true;
      equality_minimizer();
      while (drop_negative_multipliers()) {
        ++iterations_;
        equality_minimizer();
      }
      continue;
    }
    fresh = false;
    const QpStatus s = raise(p);
    if (s != QpStatus::Optimal) return finish(s, g, out);
  }
  if (!x_.allFinite()) return finish(QpStatus::NumericalError, g, out);
  finish(QpStatus::Optimal, g, out);
}

}  // namespace detail

QpWorkspace::QpWorkspace() : solver_(std::make_unique<detail::GoldfarbIdnani>()) {}
QpWorkspace::~QpWorkspace() = default;
QpWorkspace::QpWorkspace(QpWorkspace&&) noexcept = default;
QpWorkspace& QpWorkspace::operator=(QpWorkspace&&) noexcept = default;

namespace {

void check_sizes(const DenseQp::Impl& P, const Eigen::VectorXd& g, const Eigen::VectorXd& b) {
  if (g.size() != P.n || b.size() != P.m)
    throw std::invalid_argument("DenseQp::solve: g has " + std::to_string(g.size()) +
                                " entries and b " + std::to_string(b.size()) + ", expected " +
                                std::to_string(P.n) + " and " + std::to_string(P.m));
}

}  // namespace

QpResult DenseQp::solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                        const std::vector<int>& warm_active, const QpOptions& opt) const {
  check_sizes(*impl_, g, b);
  thread_local detail::GoldfarbIdnani solver;
  QpResult res;
  solver.run(*impl_, opt, g, b, warm_active, res);
  return res;
}

QpStatus DenseQp::solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                        const std::vector<int>& warm_active, QpWorkspace& ws, QpResult& out,
                        const QpOptions& opt) const {
  check_sizes(*impl_, g, b);
  if (!ws.solver_) ws.solver_ = std::make_unique<detail::GoldfarbIdnani>();  // a moved-from one
  ws.solver_->run(*impl_, opt, g, b, warm_active, out);
  return out.status;
}

QpResult solve_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                  const Eigen::VectorXd& b, const QpOptions& opt) {
  return DenseQp(H, A).solve(g, b, {}, opt);
}

}  // namespace empc::mpqp
