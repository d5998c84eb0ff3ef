#pragma once
// Identification of the paper's model (eq. 1) at one operating point from a transient record:
//   x_(k+1) - x_ss = A (x_k - x_ss) + B (u_k - u_ss) + B_f (w_k - w_ss)
// by linear least squares on the deviations (both rows of [A B B_f] at once), and its validation
// by fit percentages, 100 (1 - ||y - y_hat|| / ||y - mean y||), one step ahead and in free run.
#include <Eigen/Dense>

#include "grids/excitation.hpp"

namespace empc::grids {

struct OperatingPoint {
  Eigen::Vector2d x_ss{0, 0};  // [bar, fraction]
  Eigen::Vector2d u_ss{0, 0};  // [%, %]
  double w_ss = 0;             // fuel, mg
};

struct LinearModel {
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero(), B = Eigen::Matrix2d::Zero();
  Eigen::Vector2d B_f = Eigen::Vector2d::Zero();

  // x_(k+1) from x_k, u_k, w_k about the operating point.
  Eigen::Vector2d step(const OperatingPoint& op, const Eigen::Vector2d& x, const Eigen::Vector2d& u,
                       double w) const {
    return op.x_ss + A * (x - op.x_ss) + B * (u - op.u_ss) + B_f * (w - op.w_ss);
  }
};

struct Identified {
  LinearModel model;
  int rank = 0;              // of the (column-scaled) regressor matrix; 5 when every channel moved
  double rms_residual[2]{};  // one-step residual on the training samples, per output
};

// Uses the transitions k -> k+1 for k in [k_begin, k_end). Throws std::invalid_argument if fewer
// than 10 transitions.
Identified identify(const Record& rec, const OperatingPoint& op, std::size_t k_begin,
                    std::size_t k_end);

// Fit percentages of p_im and x_egr over the transitions in [k_begin, k_end); NaN for an output
// that does not vary there (the fit is undefined, not 100 %).
struct Fit {
  double p_im = 0, x_egr = 0;
};
Fit one_step_fit(const LinearModel& m, const OperatingPoint& op, const Record& rec,
                 std::size_t k_begin, std::size_t k_end);
// Free run: the model is started at the measured x[k_begin] and then fed only the inputs.
Fit free_run_fit(const LinearModel& m, const OperatingPoint& op, const Record& rec,
                 std::size_t k_begin, std::size_t k_end);

double fit_percent(const std::vector<double>& y, const std::vector<double>& y_hat);

double spectral_radius(const Eigen::Matrix2d& A);

}  // namespace empc::grids
