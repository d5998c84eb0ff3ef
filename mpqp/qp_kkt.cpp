// KKT residuals of a QP solution: independent of the solver, so tests and verification can judge
// any (z, lambda) pair, also one that comes from elsewhere.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mpqp/qp_dense.hpp"

namespace empc::mpqp {

double KktResidual::max() const {
  return std::max({stationarity, primal, dual, complementarity});
}

KktResidual kkt_residuals(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                          const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                          const Eigen::VectorXd& z, const Eigen::VectorXd& lambda) {
  const Eigen::Index n = H.rows(), m = A.rows();
  if (H.cols() != n || g.size() != n || z.size() != n || (m > 0 && A.cols() != n) ||
      b.size() != m || lambda.size() != m)
    throw std::invalid_argument("kkt_residuals: inconsistent sizes");
  KktResidual res;
  const Eigen::VectorXd Hz = H * z;
  const Eigen::VectorXd Atl = A.transpose() * lambda;
  const double scale = 1.0 + std::max({Hz.lpNorm<Eigen::Infinity>(), g.lpNorm<Eigen::Infinity>(),
                                       Atl.lpNorm<Eigen::Infinity>()});
  res.stationarity = (Hz + g + Atl).lpNorm<Eigen::Infinity>() / scale;
  const double zmax = z.lpNorm<Eigen::Infinity>();
  const double lmax = m > 0 ? lambda.lpNorm<Eigen::Infinity>() : 0.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const double row_scale = 1.0 + std::abs(b[i]) + A.row(i).lpNorm<Eigen::Infinity>() * zmax;
    const double slack = A.row(i).dot(z) - b[i];
    res.primal = std::max(res.primal, std::max(slack, 0.0) / row_scale);
    res.dual = std::max(res.dual, std::max(-lambda[i], 0.0) / (1.0 + lmax));
    res.complementarity = std::max(
        res.complementarity, std::abs(lambda[i]) * std::abs(slack) / ((1.0 + lmax) * row_scale));
  }
  return res;
}

double kkt_residual(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                    const Eigen::VectorXd& b, const Eigen::VectorXd& z,
                    const Eigen::VectorXd& lambda) {
  return kkt_residuals(H, g, A, b, z, lambda).max();
}

}  // namespace empc::mpqp
