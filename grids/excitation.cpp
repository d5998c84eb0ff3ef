#include "grids/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace empc::grids {

namespace {

// One channel: levels in [-1, 1], each held for a uniform random number of samples.
std::vector<double> channel(std::mt19937_64& rng, int samples, int hold_min, int hold_max,
                            int levels) {
  std::uniform_int_distribution<int> hold(hold_min, hold_max);
  std::uniform_int_distribution<int> level(0, levels - 1);
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(samples));
  int prev = -1;
  while (static_cast<int>(out.size()) < samples) {
    int l = level(rng);
    // A new level each hold, so that the signal really moves (a repeat would lengthen the hold).
    while (levels > 1 && l == prev) l = level(rng);
    prev = l;
    const double value = levels == 1 ? 0.0 : -1.0 + 2.0 * l / (levels - 1);
    for (int k = hold(rng); k > 0 && static_cast<int>(out.size()) < samples; --k)
      out.push_back(value);
  }
  return out;
}

}  // namespace

Excitation make_excitation(const Eigen::Vector2d& u_ss, double fuel_ss, double dt_s, int samples,
                           const ExcitationSettings& s, const Eigen::Vector2d& u_lo,
                           const Eigen::Vector2d& u_hi, double fuel_hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  const int hmin = std::max(1, static_cast<int>(std::lround(s.hold_min_s / dt_s)));
  const int hmax = std::max(hmin, static_cast<int>(std::lround(s.hold_max_s / dt_s)));
  const auto egr = channel(rng, samples, hmin, hmax, s.levels);
  const auto vgt = channel(rng, samples, hmin, hmax, s.levels);
  const auto fuel = channel(rng, samples, hmin, hmax, s.levels);
  Excitation ex;
  ex.u.resize(static_cast<std::size_t>(samples));
  ex.w.resize(static_cast<std::size_t>(samples));
  for (std::size_t k = 0; k < ex.u.size(); ++k) {
    // A steady state on an actuator limit is perturbed into the admissible side only (the level
    // is mirrored), so the input still moves.
    Eigen::Vector2d d(s.amp_egr_pct * egr[k], s.amp_vgt_pct * vgt[k]);
    for (int c = 0; c < 2; ++c) {
      if (u_ss(c) + d(c) < u_lo(c) || u_ss(c) + d(c) > u_hi(c)) d(c) = -d(c);
    }
    ex.u[k] = (u_ss + d).cwiseMax(u_lo).cwiseMin(u_hi);
    // Fuel likewise: at full load more fuel is not admissible (and the engine clamps it, so the
    // record would show fuel that was never injected); the level is mirrored below it.
    double dw = fuel_ss * s.amp_fuel_rel * fuel[k];
    if (fuel_ss + dw > fuel_hi) dw = -dw;
    ex.w[k] = std::clamp(fuel_ss + dw, 0.0, std::max(fuel_hi, 0.0));
  }
  return ex;
}

Record run_experiment(Plant& plant, double n_e_rpm, const Eigen::Vector2d& u_ss, double fuel_ss,
                      const Excitation& ex, double dt_s) {
  Record r;
  r.dt_s = dt_s;
  r.u = ex.u;
  r.w = ex.w;
  r.x.reserve(ex.u.size() + 1);
  r.lambda.reserve(ex.u.size() + 1);
  r.p_em_bar.reserve(ex.u.size() + 1);
  const auto push = [&](const PlantOutputs& y) {
    r.x.emplace_back(y.p_im_Pa / 1e5, y.x_egr);
    r.lambda.push_back(y.lambda_O);
    r.p_em_bar.push_back(y.p_em_Pa / 1e5);
  };
  PlantInputs in;
  in.n_e_rpm = n_e_rpm;
  in.u_delta_mg = fuel_ss;
  in.u_egr_pct = u_ss(0);
  in.u_vgt_pct = u_ss(1);
  plant.reset(in);
  push(plant.outputs());
  for (std::size_t k = 0; k < ex.u.size(); ++k) {
    in.u_delta_mg = ex.w[k];
    in.u_egr_pct = ex.u[k](0);
    in.u_vgt_pct = ex.u[k](1);
    push(plant.step(in, dt_s));
  }
  return r;
}

}  // namespace empc::grids
