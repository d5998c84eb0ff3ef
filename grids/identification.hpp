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

// Output-error refinement: starting from `start` (the least-squares model), minimises the
// free-run (simulation) error on [k_begin, k_end) by Levenberg-Marquardt with exact sensitivities,
//   min sum_k || W (x_hat_(k+1) - x_(k+1)) ||^2,  x_hat simulated from x[k_begin] with the inputs,
// W = diag(1 / std of each output over the range). The one-step least squares of eq. 1 weighs
// every sample's next-step error and so favours the fast part of the response; a low-order model
// used over a 1 s horizon (N = 50) needs the slow part right, which the free-run error measures.
// Steps that would make A unstable (spectral radius >= 0.9995) are rejected; a start beyond that
// margin is first scaled to spectral radius 0.995. Returns that (stabilised) start if no step
// improves it.
//
// With a GainPrior the cost gains a term that pulls the model's static gain toward the measured
// one (prior knowledge from the engine's steady states, see GainPrior).
struct Refined {
  LinearModel model;
  int iterations = 0;
  double cost_start = 0, cost_end = 0;  // including the prior term, if any
};

// The static gain of eq. 1, (I - A)^-1 [B B_f]: x_ss moves by G (u - u_ss, w - w_ss) when the
// inputs are held. Columns u_egr, u_vgt, fuel. Infinite entries if A has an eigenvalue 1.
Eigen::Matrix<double, 2, 3> static_gain_of(const LinearModel& m);

// Prior knowledge of the static gain: the secant gain G measured from the engine's steady states
// over the excitation's range (grids/static_gain.hpp). The transient record alone pins the gain
// of a slow mode poorly when few holds settle (the turbo's time constant reaches ~2.5 s), and a
// two-state model that fits the fast part may put a wrong static gain behind it, which the free
// run shows as drift. The prior term is
//   weight * N * sum_(i,j) (w_i a_j (G_model - G)_ij)^2,
// N the number of fitted samples, w_i = 1 / std of output i (as in the free-run cost) and a_j the
// input's excitation amplitude: a gain error is priced as the output error it causes for a held
// full-amplitude input, as if that error persisted over the fraction `weight` of the record.
// Inputs with step(j) == 0 (not measured) carry no prior.
struct GainPrior {
  Eigen::Matrix<double, 2, 3> G = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Vector3d amp = Eigen::Vector3d::Zero();  // a_j; 0 = no prior on that input
  double weight = 0.25;
};

Refined refine_output_error(const LinearModel& start, const OperatingPoint& op, const Record& rec,
                            std::size_t k_begin, std::size_t k_end, int max_iterations = 40,
                            const GainPrior* prior = nullptr);

// Least squares of eq. 1 with its static gain fixed to G: B = (I - A) G_u, B_f = (I - A) G_w, so
//   x_(k+1) - x_ss - G v_k = A (x_k - x_ss - G v_k),   v_k = (u_k - u_ss, w_k - w_ss),
// linear in A alone (4 unknowns instead of 10). A start for the output-error refinement whose
// slow mode ends where the steady states say it must.
LinearModel identify_gain_constrained(const Record& rec, const OperatingPoint& op,
                                      std::size_t k_begin, std::size_t k_end,
                                      const Eigen::Matrix<double, 2, 3>& G);

// The identification the grid uses: the output-error refinement (with the prior) from two starts,
// the least-squares model of eq. 1 and the gain-constrained one; the lower training cost wins
// (both costs are on the training range only). `start_used` is 0 (least squares) or 1.
struct PriorIdentified {
  Refined refined;
  int start_used = 0;
  double cost[2]{};  // end cost of each start
};
PriorIdentified identify_with_gain_prior(const Identified& ls, const OperatingPoint& op,
                                         const Record& rec, std::size_t k_begin, std::size_t k_end,
                                         const GainPrior& prior);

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
