#pragma once
// The static gain of the engine about an operating point, from its steady states: what a
// calibration engineer measures on the test bench (hold the inputs, wait, read the outputs), and
// prior knowledge for the identification of eq. 1 (grids/identification.hpp, GainPrior).
//
// The gain is the secant over the excitation's own range, G(:, j) = (x_ss(u + a_j e_j) -
// x_ss(u - a_j e_j)) / (2 a_j), not the tangent: eq. 1 is fitted to perturbations of +-a_j, and
// near closed VGT (data/engine/MODEL.md) the tangent changes sign inside that range. Where the
// excitation is one-sided (a steady state on an input limit, the fuel at full load: the level is
// mirrored) the secant is one-sided over the same range.
#include <Eigen/Dense>

#include "grids/plant.hpp"

namespace empc::grids {

struct StaticGain {
  // Columns: d x / d u_egr [per %], d x / d u_vgt [per %], d x / d fuel [per mg]; rows: p_im bar,
  // x_egr fraction.
  Eigen::Matrix<double, 2, 3> G = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Vector3d step = Eigen::Vector3d::Zero();  // the secant's width per input (0: not measured)
  int solves = 0;                                  // steady states used
};

// `amp` = half range per input (u_egr %, u_vgt %, fuel mg); inputs stay in [u_lo, u_hi] and fuel
// <= fuel_hi. Uses plant.reset (a steady-state solve) and leaves the plant at the last of them.
StaticGain measure_static_gain(Plant& plant, double n_e_rpm, const Eigen::Vector2d& u_ss,
                               double w_ss, const Eigen::Vector3d& amp, const Eigen::Vector2d& u_lo,
                               const Eigen::Vector2d& u_hi, double fuel_hi);

}  // namespace empc::grids
