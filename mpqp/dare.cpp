#include "mpqp/dare.hpp"

#include "mpqp/tolerances.hpp"

namespace empc::mpqp {

Eigen::MatrixXd riccati_fixed_point(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                    const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Eigen::MatrixXd P = Q;
  for (int it = 0; it < tol::kDareMaxIterations; ++it) {
    const Eigen::MatrixXd S = R + B.transpose() * P * B;
    const Eigen::MatrixXd Pn =
        Q + A.transpose() * P * A - A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A);
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    P = 0.5 * (Pn + Pn.transpose());
    if (change <= tol::kDareConverged * (1.0 + P.cwiseAbs().maxCoeff())) break;
  }
  return P;
}

}  // namespace empc::mpqp
