#pragma once
// The project's dense online QP solver (the online MPC and the reference of every verification):
//   min_z 1/2 z'Hz + g'z   s.t.   A z <= b
// with H symmetric positive definite. The method is the dual active-set method of Goldfarb and
// Idnani (qp_dense.cpp), with the active constraints' factorization kept in the H^-1 metric
// (qp_factor.hpp) and updated by Givens rotations when a constraint enters or leaves.
#include <Eigen/Dense>
#include <memory>
#include <vector>

namespace empc::mpqp {

enum class QpStatus { Optimal, Infeasible, IterationLimit, NumericalError };
const char* to_string(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::NumericalError;
  Eigen::VectorXd z;       // primal solution (for Infeasible: the last dual iterate's point)
  Eigen::VectorXd lambda;  // multipliers, one per row of A (0 for rows outside the working set)
  // Working set at the solution (indices into A's rows): linearly independent rows, at most n,
  // every one satisfied with equality. Rows that hold with equality but depend linearly on the
  // working set (several constraints through one vertex, duplicated rows) are not in it.
  std::vector<int> active;
  double objective = 0.0;  // 1/2 z'Hz + g'z
  int iterations = 0;      // constraints added or dropped (0 when the warm start was optimal)
};

struct QpOptions {
  int max_iterations = 1000;
  // A row counts as violated when a_i z - b_i > feasibility_tol * (1 + |b_i|) with the row scaled
  // to unit norm (rows are normalized internally; lambda is reported for the rows as given).
  double feasibility_tol = 1e-12;
  // A row whose normal, in the H^-1 metric, has a component orthogonal to the working set's
  // normals below dependence_tol times its length counts as linearly dependent on them.
  double dependence_tol = 1e-12;
};

namespace detail {
class GoldfarbIdnani;
}

// One solver's vectors and matrices (the working set's factorization, the iterates), kept from
// solve to solve: after the first solve of a given size, a solve through a workspace allocates
// nothing (what an online controller on an ECU would do; tests/runtime/test_dense_qp_no_alloc).
// One workspace per thread; it may serve DenseQps of different sizes (it then regrows once).
class QpWorkspace {
 public:
  QpWorkspace();
  ~QpWorkspace();
  QpWorkspace(QpWorkspace&&) noexcept;
  QpWorkspace& operator=(QpWorkspace&&) noexcept;
  QpWorkspace(const QpWorkspace&) = delete;
  QpWorkspace& operator=(const QpWorkspace&) = delete;

 private:
  friend class DenseQp;
  std::unique_ptr<detail::GoldfarbIdnani> solver_;
};

// Factorizes H once (Cholesky) so repeated solves with the same H and A (an MPC's steps, a
// verification's samples) cost only the active-set iterations. Warm start from a previous
// working set is supported: its rows are taken as equalities, rows whose multiplier comes out
// negative are dropped, and the dual iterations continue from there; a wrong working set costs
// iterations, never correctness. solve() is const and thread-safe (all workspace is per call,
// or the caller's QpWorkspace).
class DenseQp {
 public:
  // Throws std::invalid_argument for mismatched sizes or an H that is not positive definite.
  DenseQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A);
  QpResult solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                 const std::vector<int>& warm_active = {}, const QpOptions& opt = {}) const;
  // The same solve into the caller's workspace and result, whose storage is reused: with both
  // kept from a previous solve of this size (and warm_active's capacity at least n), nothing is
  // allocated. warm_active may be `out.active` itself (it is read before `out` is written).
  // Returns out.status. Same results as solve() to the last bit.
  QpStatus solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                 const std::vector<int>& warm_active, QpWorkspace& ws, QpResult& out,
                 const QpOptions& opt = {}) const;

  int n() const;
  int m() const;

  struct Impl;

 private:
  std::shared_ptr<const Impl> impl_;
};

// One-shot convenience.
QpResult solve_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                  const Eigen::VectorXd& b, const QpOptions& opt = {});

// KKT residuals of (z, lambda) for the QP above, each scaled so that 1e-9 means "right to nine
// digits" whatever the problem's magnitude. With s_i = 1 + |b_i| + ||a_i||_inf ||z||_inf:
//   stationarity    ||Hz + g + A'lambda||_inf / (1 + max(||Hz||_inf, ||g||_inf, ||A'lambda||_inf))
//   primal          max_i max(0, a_i z - b_i) / s_i
//   dual            max_i max(0, -lambda_i) / (1 + ||lambda||_inf)
//   complementarity max_i |lambda_i| |a_i z - b_i| / ((1 + ||lambda||_inf) s_i)
struct KktResidual {
  double stationarity = 0.0;
  double primal = 0.0;
  double dual = 0.0;
  double complementarity = 0.0;
  double max() const;
};
KktResidual kkt_residuals(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                          const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                          const Eigen::VectorXd& z, const Eigen::VectorXd& lambda);
// The largest of the four.
double kkt_residual(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                    const Eigen::VectorXd& b, const Eigen::VectorXd& z,
                    const Eigen::VectorXd& lambda);

}  // namespace empc::mpqp
