#pragma once
// A small primal active-set QP solver used inside the offline solver (to find the active set at a
// point just across a facet, and at the start):  min 1/2 z'Hz + g'z  s.t.  A z <= b.
// Phase I is an LP for the least violation; phase II keeps a linearly independent working set.
// It is deliberately a different method from the dense dual solver (qp_dense.hpp), which is the
// reference of the checks, so the checks do not verify the solver against itself.
#include <Eigen/Dense>
#include <vector>

#include "mpqp/qp_dense.hpp"

namespace empc::mpqp {

class PrimalQp {
 public:
  PrimalQp(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A);
  // status Optimal or Infeasible (or IterationLimit); lambda per row of A, active = working set.
  QpResult solve(const Eigen::VectorXd& g, const Eigen::VectorXd& b, double feas_tol = 1e-9) const;

 private:
  Eigen::MatrixXd H_, A_;  // A_ with unit-norm rows (zero rows kept as zero)
  Eigen::VectorXd scale_;  // 1 / original row norm (0 for zero rows)
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace empc::mpqp
