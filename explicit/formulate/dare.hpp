#pragma once
// The discrete algebraic Riccati equation
//   P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q
// for the MPC terminal weights. Solved by the structure-preserving doubling algorithm, which
// converges quadratically and needs no eigen-decomposition; Q may be only positive semidefinite
// (the FB MPC's Q = diag(0, Q_e) is), as long as (A, B) is stabilizable and (Q, A) detectable.
#include <Eigen/Dense>

namespace empc::expl {

struct DareResult {
  Eigen::MatrixXd P;    // stabilizing solution, symmetric positive semidefinite
  Eigen::MatrixXd K;    // optimal gain, u = -K x
  double residual = 0;  // max-abs of the DARE residual, relative to max(1, |P|)
  int iterations = 0;
  bool converged = false;
};

DareResult solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, double tol = 1e-13, int max_iterations = 100);

// Residual of the equation at P, max-abs, relative to max(1, |P|).
double dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& P);

}  // namespace empc::expl
