#include "explicit/formulate/dare.hpp"

#include <stdexcept>

#include "explicit/tolerances.hpp"

namespace empc::expl {

double dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd S = R + B.transpose() * P * B;
  const Eigen::MatrixXd BtPA = B.transpose() * P * A;
  const Eigen::MatrixXd res =
      A.transpose() * P * A - BtPA.transpose() * S.ldlt().solve(BtPA) + Q - P;
  return res.cwiseAbs().maxCoeff() / std::max(1.0, P.cwiseAbs().maxCoeff());
}

DareResult solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, double tol, int max_iterations) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != B.cols() ||
      R.cols() != B.cols())
    throw std::invalid_argument("solve_dare: inconsistent dimensions");
  Eigen::LLT<Eigen::MatrixXd> Rllt(R);
  if (Rllt.info() != Eigen::Success)
    throw std::invalid_argument("solve_dare: R must be positive definite");

  // SDA (Chu, Fan, Lin 2005): A_k, G_k = B R^-1 B', H_k -> P.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * Rllt.solve(B.transpose());
  Eigen::MatrixXd Hk = Q;
  DareResult out;
  for (int it = 1; it <= max_iterations; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + Gk * Hk);
    const Eigen::MatrixXd WA = W.solve(Ak);  // (I + G H)^-1 A
    const Eigen::MatrixXd WG = W.solve(Gk);  // (I + G H)^-1 G
    const Eigen::MatrixXd Hn = Hk + Ak.transpose() * Hk * WA;
    Gk = Gk + Ak * WG * Ak.transpose();
    Gk = 0.5 * (Gk + Gk.transpose());
    Ak = Ak * WA;
    const double change = (Hn - Hk).cwiseAbs().maxCoeff() / std::max(1.0, Hn.cwiseAbs().maxCoeff());
    Hk = 0.5 * (Hn + Hn.transpose());
    out.iterations = it;
    if (!Hk.allFinite()) break;
    if (change < tol) {
      out.converged = true;
      break;
    }
  }
  out.P = Hk;
  const Eigen::MatrixXd S = R + B.transpose() * Hk * B;
  out.K = S.ldlt().solve(B.transpose() * Hk * A);
  out.residual = out.P.allFinite() ? dare_residual(A, B, Q, R, out.P) : INFINITY;
  out.converged = out.converged && out.residual < tol::kDareResidual;
  return out;
}

}  // namespace empc::expl
