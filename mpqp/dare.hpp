#pragma once
// The terminal weight of the generated MPC problems (benchmarks.hpp, airpath_mpc.hpp): the
// stabilizing solution of the discrete algebraic Riccati equation, by iterating the Riccati
// recursion from Q to its fixed point (relative change 1e-12). Small systems only; the project's
// own MPC formulation has its own DARE (explicit/).
#include <Eigen/Dense>

namespace empc::mpqp {

Eigen::MatrixXd riccati_fixed_point(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                    const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R);

}  // namespace empc::mpqp
