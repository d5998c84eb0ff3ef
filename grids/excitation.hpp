#pragma once
// Transient experiments for identification: multi-level random perturbations of u_egr, u_vgt and
// fuel around a steady state, each channel holding a level for a random time, sampled at dt.
// With levels = 2 each channel is a (random-length) PRBS. Signals are deterministic for a seed.
#include <Eigen/Dense>
#include <vector>

#include "grids/grid_config.hpp"
#include "grids/plant.hpp"

namespace empc::grids {

// Samples in model units: x in [bar, fraction], u in %, w (fuel) in mg. x has one sample more than
// u and w: x[k+1] is the state after holding u[k], w[k] for one sample from x[k].
struct Record {
  double dt_s = 0.02;
  std::vector<Eigen::Vector2d> x, u;
  std::vector<double> w;
  std::vector<double> lambda, p_em_bar;  // beside x: for the limit remapping and the report
  std::size_t samples() const { return u.size(); }
};

// The input sequence alone: u_ss and fuel_ss plus the perturbations, kept inside [u_lo, u_hi] and
// fuel <= fuel_hi (the full-load fuel at the point's speed).
struct Excitation {
  std::vector<Eigen::Vector2d> u;
  std::vector<double> w;
};
Excitation make_excitation(const Eigen::Vector2d& u_ss, double fuel_ss, double dt_s, int samples,
                           const ExcitationSettings& s, const Eigen::Vector2d& u_lo,
                           const Eigen::Vector2d& u_hi, double fuel_hi, unsigned seed);

// Starts the plant at the steady state for (u_ss, fuel_ss) and applies the excitation.
Record run_experiment(Plant& plant, double n_e_rpm, const Eigen::Vector2d& u_ss, double fuel_ss,
                      const Excitation& ex, double dt_s);

}  // namespace empc::grids
