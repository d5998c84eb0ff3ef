#pragma once
// The project's dense online QP solver (the online MPC and the reference of every verification):
//   min_z 1/2 z'Hz + g'z   s.t.   A z <= b
// with H symmetric positive definite. Interface only here; see qp_dense.cpp for the method.
#include <Eigen/Dense>
#include <memory>
#include <vector>

namespace empc::mpqp {

enum class QpStatus { Optimal, Infeasible, IterationLimit, NumericalError };
const char* to_string(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::NumericalError;
  Eigen::VectorXd z;        // primal solution
  Eigen::VectorXd lambda;   // multipliers, one per row of A (0 for inactive rows)
  std::vector<int> active;  // working set at the solution (indices into A's rows)
  double objective = 0.0;   // 1/2 z'Hz + g'z
  int iterations = 0;
};

struct QpOptions {
  int max_iterations = 1000;
  double feasibility_tol = 1e-12;  // relative, on A z <= b
};

// Factorizes H once (Cholesky) so repeated solves with the same H and A (an MPC's steps, a
// verification's samples) cost only the active-set iterations. Warm start from a previous
// working set is supported.
class DenseQp {
 public:
  DenseQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A);
  QpResult solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b,
                 const std::vector<int>& warm_active = {}, const QpOptions& opt = {}) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

// One-shot convenience.
QpResult solve_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                  const Eigen::VectorXd& b, const QpOptions& opt = {});

}  // namespace empc::mpqp
