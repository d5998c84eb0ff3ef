#include "grids/limits.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "grids/tolerances.hpp"

namespace empc::grids {

StateLimits remap_limits(const Record& rec, const OperatingPoint& op, std::size_t k_begin,
                         std::size_t k_end, const LimitSettings& s) {
  if (k_end > rec.samples() || k_begin + 4 > k_end)
    throw std::invalid_argument("remap_limits: need at least 4 samples inside the record");
  const Eigen::Index n = static_cast<Eigen::Index>(k_end - k_begin);
  // lambda at sample k is explained by x at sample k and the fuel held over the previous sample
  // (the engine's lambda uses the fuel of the current cycle, which the record holds in w[k-1]).
  Eigen::MatrixXd phi(n, 4);
  Eigen::VectorXd y(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const std::size_t k = k_begin + static_cast<std::size_t>(r) + 1;
    phi(r, 0) = 1.0;
    phi.row(r).segment<2>(1) = (rec.x[k] - op.x_ss).transpose();
    phi(r, 3) = rec.w[k - 1] - op.w_ss;
    y(r) = rec.lambda[k];
  }
  Eigen::VectorXd scale(4);
  for (int c = 0; c < 4; ++c) {
    const double norm = phi.col(c).norm();
    scale(c) = norm > 0 ? 1.0 / norm : 0.0;
  }
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(phi * scale.asDiagonal());
  cod.setThreshold(tol::kRegressorRank);
  const Eigen::VectorXd coef = scale.asDiagonal() * cod.solve(y);
  StateLimits out;
  out.lambda_ss = coef(0);
  out.lambda_grad = coef.segment<2>(1);
  const double var = (y.array() - y.mean()).square().sum();
  const double res = (y - phi * coef).squaredNorm();
  out.lambda_r2 = var > tol::kStillLambda * (1 + y.squaredNorm())
                      ? 1.0 - res / var
                      : std::numeric_limits<double>::quiet_NaN();
  out.C.resize(2, 2);
  out.d.resize(2);
  out.C.row(0) = -out.lambda_grad.transpose();
  out.d(0) = out.lambda_ss - s.lambda_min - out.lambda_grad.dot(op.x_ss);
  out.C.row(1) << 1.0, 0.0;
  out.d(1) = s.p_im_max_bar;
  out.names = {"smoke_lambda", "p_im_max"};
  return out;
}

}  // namespace empc::grids
