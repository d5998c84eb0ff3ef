#include "grids/identification.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "grids/tolerances.hpp"

namespace empc::grids {

Identified identify(const Record& rec, const OperatingPoint& op, std::size_t k_begin,
                    std::size_t k_end) {
  if (k_end > rec.samples() || k_begin + 10 > k_end)
    throw std::invalid_argument("identify: need at least 10 transitions inside the record");
  const Eigen::Index n = static_cast<Eigen::Index>(k_end - k_begin);
  Eigen::MatrixXd phi(n, 5), y(n, 2);
  for (Eigen::Index r = 0; r < n; ++r) {
    const std::size_t k = k_begin + static_cast<std::size_t>(r);
    phi.row(r).head<2>() = (rec.x[k] - op.x_ss).transpose();
    phi.row(r).segment<2>(2) = (rec.u[k] - op.u_ss).transpose();
    phi(r, 4) = rec.w[k] - op.w_ss;
    y.row(r) = (rec.x[k + 1] - op.x_ss).transpose();
  }
  // Column scaling: pressures in bar, EGR fractions, valve % and fuel mg differ by orders of
  // magnitude; scaled columns keep the rank decision meaningful. A channel that never moved gives
  // a zero column, whose coefficient the minimum-norm solution sets to 0.
  Eigen::VectorXd scale(5);
  for (int c = 0; c < 5; ++c) {
    const double norm = phi.col(c).norm();
    scale(c) = norm > 0 ? 1.0 / norm : 0.0;
  }
  const Eigen::MatrixXd phis = phi * scale.asDiagonal();
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(phis);
  cod.setThreshold(tol::kRegressorRank);
  const Eigen::MatrixXd theta = scale.asDiagonal() * cod.solve(y);  // 5 x 2
  Identified out;
  out.rank = static_cast<int>(cod.rank());
  out.model.A = theta.topRows<2>().transpose();
  out.model.B = theta.middleRows<2>(2).transpose();
  out.model.B_f = theta.row(4).transpose();
  const Eigen::MatrixXd res = y - phi * theta;
  for (int c = 0; c < 2; ++c) out.rms_residual[c] = std::sqrt(res.col(c).squaredNorm() / n);
  return out;
}

double fit_percent(const std::vector<double>& y, const std::vector<double>& y_hat) {
  if (y.empty() || y.size() != y_hat.size()) return std::numeric_limits<double>::quiet_NaN();
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double num = 0, den = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    num += (y[k] - y_hat[k]) * (y[k] - y_hat[k]);
    den += (y[k] - mean) * (y[k] - mean);
  }
  // An output that does not move (relative to its size) has no defined fit.
  const double size = std::max(tol::kOutputSizeFloor, std::abs(mean));
  if (!(std::sqrt(den / static_cast<double>(y.size())) > tol::kStillOutput * size))
    return std::numeric_limits<double>::quiet_NaN();
  return 100.0 * (1.0 - std::sqrt(num) / std::sqrt(den));
}

namespace {

Fit fits(const Record& rec, std::size_t k_begin, std::size_t k_end,
         const std::vector<Eigen::Vector2d>& pred) {
  std::vector<double> y0, y1, h0, h1;
  for (std::size_t k = k_begin; k < k_end; ++k) {
    y0.push_back(rec.x[k + 1](0));
    y1.push_back(rec.x[k + 1](1));
    h0.push_back(pred[k - k_begin](0));
    h1.push_back(pred[k - k_begin](1));
  }
  return {fit_percent(y0, h0), fit_percent(y1, h1)};
}

void check_range(const Record& rec, std::size_t k_begin, std::size_t k_end) {
  if (k_end > rec.samples() || k_begin >= k_end)
    throw std::invalid_argument("fit: sample range outside the record");
}

}  // namespace

Fit one_step_fit(const LinearModel& m, const OperatingPoint& op, const Record& rec,
                 std::size_t k_begin, std::size_t k_end) {
  check_range(rec, k_begin, k_end);
  std::vector<Eigen::Vector2d> pred;
  for (std::size_t k = k_begin; k < k_end; ++k)
    pred.push_back(m.step(op, rec.x[k], rec.u[k], rec.w[k]));
  return fits(rec, k_begin, k_end, pred);
}

Fit free_run_fit(const LinearModel& m, const OperatingPoint& op, const Record& rec,
                 std::size_t k_begin, std::size_t k_end) {
  check_range(rec, k_begin, k_end);
  std::vector<Eigen::Vector2d> pred;
  Eigen::Vector2d x = rec.x[k_begin];
  for (std::size_t k = k_begin; k < k_end; ++k) {
    x = m.step(op, x, rec.u[k], rec.w[k]);
    pred.push_back(x);
  }
  return fits(rec, k_begin, k_end, pred);
}

namespace {

using Theta = Eigen::Matrix<double, 5, 2>;  // rows: x1, x2, u1, u2, w; columns: outputs

Theta theta_of(const LinearModel& m) {
  Theta t;
  t.topRows<2>() = m.A.transpose();
  t.middleRows<2>(2) = m.B.transpose();
  t.row(4) = m.B_f.transpose();
  return t;
}

LinearModel model_of(const Theta& t) {
  LinearModel m;
  m.A = t.topRows<2>().transpose();
  m.B = t.middleRows<2>(2).transpose();
  m.B_f = t.row(4).transpose();
  return m;
}

// Free-run residuals (weighted) and, if J is given, their exact Jacobian w.r.t. the 10 entries of
// Theta (column-major: entry (r, c) is parameter c * 5 + r).
double simulate(const Theta& t, const OperatingPoint& op, const Record& rec, std::size_t k0,
                std::size_t k1, const Eigen::Vector2d& w, Eigen::VectorXd* res,
                Eigen::MatrixXd* J) {
  const Eigen::Index n = static_cast<Eigen::Index>(k1 - k0);
  if (res) res->resize(2 * n);
  if (J) J->setZero(2 * n, 10);
  const Eigen::Matrix2d A = t.topRows<2>().transpose();
  Eigen::Vector2d z = rec.x[k0] - op.x_ss;
  Eigen::Matrix<double, 2, 10> S = Eigen::Matrix<double, 2, 10>::Zero();  // dz / dtheta
  double cost = 0;
  for (Eigen::Index r = 0; r < n; ++r) {
    const std::size_t k = k0 + static_cast<std::size_t>(r);
    Eigen::Matrix<double, 5, 1> phi;
    phi << z, rec.u[k] - op.u_ss, rec.w[k] - op.w_ss;
    if (J) {
      // d z_(k+1) / d theta(r, c) = e_c phi(r) + A dz_k / d theta(r, c)
      Eigen::Matrix<double, 2, 10> Sn = A * S;
      for (int c = 0; c < 2; ++c)
        for (int q = 0; q < 5; ++q) Sn(c, c * 5 + q) += phi(q);
      S = Sn;
    }
    z = t.transpose() * phi;
    const Eigen::Vector2d e = (z - (rec.x[k + 1] - op.x_ss)).cwiseProduct(w);
    cost += e.squaredNorm();
    if (res) res->segment<2>(2 * r) = e;
    if (J) J->middleRows<2>(2 * r) = w.asDiagonal() * S;
  }
  return cost;
}

}  // namespace

Eigen::Matrix<double, 2, 3> static_gain_of(const LinearModel& m) {
  Eigen::Matrix<double, 2, 3> Bb;
  Bb << m.B, m.B_f;
  const Eigen::Matrix2d M = Eigen::Matrix2d::Identity() - m.A;
  if (!(std::abs(M.determinant()) > tol::kTinyScale))
    return Eigen::Matrix<double, 2, 3>::Constant(std::numeric_limits<double>::infinity());
  return M.inverse() * Bb;
}

namespace {

// The prior's residuals (6: output i, input j at 3 * i + j) and, if J is given, their exact
// Jacobian w.r.t. Theta (same parameter order as simulate). With M = I - A, G_m = M^-1 [B B_f]:
// dG_m = M^-1 (dA G_m + d[B B_f]).
void prior_rows(const Theta& t, const GainPrior& prior, double scale, const Eigen::Vector2d& w,
                Eigen::Matrix<double, 6, 1>* res, Eigen::Matrix<double, 6, 10>* J) {
  const LinearModel m = model_of(t);
  const Eigen::Matrix<double, 2, 3> Gm = static_gain_of(m);
  const Eigen::Matrix2d Minv = (Eigen::Matrix2d::Identity() - m.A).inverse();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      (*res)(3 * i + j) = scale * w(i) * prior.amp(j) * (Gm(i, j) - prior.G(i, j));
  if (!J) return;
  J->setZero();
  for (int c = 0; c < 2; ++c)
    for (int q = 0; q < 5; ++q) {
      // Parameter theta(q, c) is A(c, q) (q < 2), B(c, q - 2) (q = 2, 3) or B_f(c) (q = 4).
      Eigen::RowVector3d row = Eigen::RowVector3d::Zero();
      if (q < 2)
        row = Gm.row(q);
      else
        row(q - 2) = 1.0;
      const Eigen::Matrix<double, 2, 3> dG = Minv.col(c) * row;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j)
          (*J)(3 * i + j, c * 5 + q) = scale * w(i) * prior.amp(j) * dG(i, j);
    }
}

// Free-run cost plus the prior term; residuals and Jacobian stacked (prior rows last).
double total_cost(const Theta& t, const OperatingPoint& op, const Record& rec, std::size_t k0,
                  std::size_t k1, const Eigen::Vector2d& w, const GainPrior* prior,
                  Eigen::VectorXd* res, Eigen::MatrixXd* J) {
  Eigen::VectorXd r_sim;
  Eigen::MatrixXd J_sim;
  double cost = simulate(t, op, rec, k0, k1, w, res ? &r_sim : nullptr, J ? &J_sim : nullptr);
  if (!prior) {
    if (res) *res = std::move(r_sim);
    if (J) *J = std::move(J_sim);
    return cost;
  }
  const double scale = std::sqrt(prior->weight * static_cast<double>(k1 - k0));
  Eigen::Matrix<double, 6, 1> r_p;
  Eigen::Matrix<double, 6, 10> J_p;
  prior_rows(t, *prior, scale, w, &r_p, J ? &J_p : nullptr);
  cost += r_p.squaredNorm();
  if (res) {
    res->resize(r_sim.size() + 6);
    *res << r_sim, r_p;
  }
  if (J) {
    J->resize(J_sim.rows() + 6, 10);
    *J << J_sim, J_p;
  }
  return cost;
}

}  // namespace

Refined refine_output_error(const LinearModel& start, const OperatingPoint& op, const Record& rec,
                            std::size_t k_begin, std::size_t k_end, int max_iterations,
                            const GainPrior* prior) {
  if (k_end > rec.samples() || k_begin + 10 > k_end)
    throw std::invalid_argument("refine_output_error: need at least 10 transitions");
  // Weights: one over each output's spread on the range (0 for an output that does not move).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero(), w;
  for (std::size_t k = k_begin + 1; k <= k_end; ++k) mean += rec.x[k];
  mean /= static_cast<double>(k_end - k_begin);
  Eigen::Vector2d var = Eigen::Vector2d::Zero();
  for (std::size_t k = k_begin + 1; k <= k_end; ++k) var += (rec.x[k] - mean).cwiseAbs2();
  var /= static_cast<double>(k_end - k_begin);
  for (int c = 0; c < 2; ++c) w(c) = var(c) > tol::kStillVariance ? 1.0 / std::sqrt(var(c)) : 0.0;

  Refined out;
  // A start at or beyond the stability margin (a slow mode the least squares placed on or
  // outside the unit circle) is pulled inside it, A scaled to spectral radius 0.995, so the
  // search can start; without that the unstable start would be returned as it is.
  LinearModel begin = start;
  const double rho0 = spectral_radius(start.A);
  if (std::isfinite(rho0) && !(rho0 < tol::kStabilityMargin)) begin.A *= tol::kStartRadius / rho0;
  Theta t = theta_of(begin);
  Eigen::VectorXd res;
  Eigen::MatrixXd J;
  double cost = total_cost(t, op, rec, k_begin, k_end, w, prior, &res, &J);
  out.cost_start = cost;
  if (!std::isfinite(cost) || !(spectral_radius(begin.A) < tol::kStabilityMargin)) {
    out.model = start;
    out.cost_end = cost;
    return out;
  }
  double mu = tol::kDampingStart;
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * res;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd H = JtJ;
      H.diagonal() += mu * JtJ.diagonal().cwiseMax(tol::kDampingFloor * JtJ.diagonal().maxCoeff());
      const Eigen::VectorXd step = H.ldlt().solve(-g);
      Theta tn = t;
      for (int c = 0; c < 2; ++c)
        for (int q = 0; q < 5; ++q) tn(q, c) += step(c * 5 + q);
      const Eigen::Matrix2d An = tn.topRows<2>().transpose();
      const double cn = spectral_radius(An) < tol::kStabilityMargin
                            ? total_cost(tn, op, rec, k_begin, k_end, w, prior, nullptr, nullptr)
                            : std::numeric_limits<double>::infinity();
      if (std::isfinite(cn) && cn < cost) {
        const double gain = (cost - cn) / std::max(cost, tol::kTinyScale);
        t = tn;
        cost = total_cost(t, op, rec, k_begin, k_end, w, prior, &res, &J);
        mu = std::max(mu / 3, tol::kDampingMin);
        improved = true;
        out.iterations = it + 1;
        if (gain < tol::kConverged) it = max_iterations;  // converged
      } else {
        mu *= 8;
      }
    }
    if (!improved) break;
  }
  out.model = model_of(t);
  out.cost_end = cost;
  return out;
}

LinearModel identify_gain_constrained(const Record& rec, const OperatingPoint& op,
                                      std::size_t k_begin, std::size_t k_end,
                                      const Eigen::Matrix<double, 2, 3>& G) {
  if (k_end > rec.samples() || k_begin + 10 > k_end)
    throw std::invalid_argument("identify_gain_constrained: need at least 10 transitions");
  const Eigen::Index n = static_cast<Eigen::Index>(k_end - k_begin);
  Eigen::MatrixXd phi(n, 2), y(n, 2);
  for (Eigen::Index r = 0; r < n; ++r) {
    const std::size_t k = k_begin + static_cast<std::size_t>(r);
    const Eigen::Vector3d v(rec.u[k](0) - op.u_ss(0), rec.u[k](1) - op.u_ss(1), rec.w[k] - op.w_ss);
    const Eigen::Vector2d gv = G * v;
    phi.row(r) = (rec.x[k] - op.x_ss - gv).transpose();
    y.row(r) = (rec.x[k + 1] - op.x_ss - gv).transpose();
  }
  Eigen::Vector2d scale;
  for (int c = 0; c < 2; ++c) {
    const double norm = phi.col(c).norm();
    scale(c) = norm > 0 ? 1.0 / norm : 0.0;
  }
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(phi * scale.asDiagonal());
  cod.setThreshold(tol::kRegressorRank);
  const Eigen::MatrixXd theta = scale.asDiagonal() * cod.solve(y);  // 2 x 2 = A^T
  LinearModel m;
  m.A = theta.transpose();
  const Eigen::Matrix2d M = Eigen::Matrix2d::Identity() - m.A;
  m.B = M * G.leftCols<2>();
  m.B_f = M * G.col(2);
  return m;
}

PriorIdentified identify_with_gain_prior(const Identified& ls, const OperatingPoint& op,
                                         const Record& rec, std::size_t k_begin, std::size_t k_end,
                                         const GainPrior& prior) {
  PriorIdentified out;
  const LinearModel starts[2] = {ls.model,
                                 identify_gain_constrained(rec, op, k_begin, k_end, prior.G)};
  for (int s = 0; s < 2; ++s) {
    const Refined r = refine_output_error(starts[s], op, rec, k_begin, k_end, 40, &prior);
    const bool stable = spectral_radius(r.model.A) < tol::kStabilityMargin;
    out.cost[s] = stable ? r.cost_end : std::numeric_limits<double>::infinity();
    if (s == 0 || out.cost[s] < out.cost[out.start_used]) {
      out.refined = r;
      out.start_used = s;
    }
  }
  return out;
}

double spectral_radius(const Eigen::Matrix2d& A) {
  return Eigen::EigenSolver<Eigen::Matrix2d>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace empc::grids
