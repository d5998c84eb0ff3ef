#include "test_plants.hpp"

#include <cmath>

namespace empc::grids::test {

namespace {
const Eigen::Vector2d kXop(1.2, 0.1);
const Eigen::Vector2d kUop(40.0, 60.0);
constexpr double kWop = 100.0;

Eigen::Vector2d u_of(const PlantInputs& in) {
  return {in.u_egr_pct, in.u_vgt_pct};
}
}  // namespace

Eigen::Matrix2d LinearTestPlant::A_of(double n_e_rpm) {
  const double s = (n_e_rpm - 500.0) / 1500.0;  // 0..1 over the speed range
  Eigen::Matrix2d A;
  A << 0.93 - 0.10 * s, -0.08, 0.004 + 0.01 * s, 0.88 - 0.05 * s;
  return A;
}

Eigen::Matrix2d LinearTestPlant::B_true() {
  Eigen::Matrix2d B;
  // p_im falls as the EGR valve opens or the VGT opens; x_egr rises with the EGR valve and a
  // closed VGT.
  B << -0.0004, -0.0025, 0.0012, -0.0003;
  return B;
}

Eigen::Vector2d LinearTestPlant::Bf_true() {
  return {0.0008, -0.0001};
}

LinearTestPlant::LinearTestPlant(double noise_std, unsigned seed)
    : noise_std_(noise_std), seed_(seed), rng_state_(seed * 2654435761ull + 1) {}

double LinearTestPlant::noise() const {
  if (noise_std_ == 0) return 0;
  // Box-Muller on a small LCG: deterministic and independent of the standard library.
  const auto uniform = [this] {
    rng_state_ = rng_state_ * 6364136223846793005ull + 1442695040888963407ull;
    return ((rng_state_ >> 11) + 0.5) / 9007199254740992.0;
  };
  const double u1 = uniform(), u2 = uniform();
  return noise_std_ * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

Eigen::Vector2d LinearTestPlant::equilibrium(const PlantInputs& u) {
  const Eigen::Matrix2d A = A_of(u.n_e_rpm);
  return kXop + (Eigen::Matrix2d::Identity() - A)
                    .lu()
                    .solve(B_true() * (u_of(u) - kUop) + Bf_true() * (u.u_delta_mg - kWop));
}

PlantOutputs LinearTestPlant::outputs_of(const Eigen::Vector2d& x, const PlantInputs& u) {
  PlantOutputs y;
  y.p_im_Pa = x(0) * 1e5;
  y.x_egr = x(1);
  y.lambda_O = 2.0 + lambda_grad().dot(x - kXop) + lambda_fuel() * (u.u_delta_mg - kWop);
  y.p_em_Pa = y.p_im_Pa + 1e5 * (0.2 + 0.006 * (100.0 - u.u_vgt_pct));
  y.omega_t_rad_s = 8000 + 4000 * (x(0) - 1.0);
  y.W_c_kg_s = 0.2;
  return y;
}

void LinearTestPlant::reset(const PlantInputs& u) {
  x_ = equilibrium(u);
  last_ = u;
  rng_state_ = seed_ * 2654435761ull + 1;
}

PlantOutputs LinearTestPlant::step(const PlantInputs& u, double) {
  x_ = kXop + A_of(u.n_e_rpm) * (x_ - kXop) + B_true() * (u_of(u) - kUop) +
       Bf_true() * (u.u_delta_mg - kWop);
  last_ = u;
  return outputs();
}

PlantOutputs LinearTestPlant::outputs() const {
  PlantOutputs y = outputs_of(x_, last_);
  y.p_im_Pa += 1e5 * noise();
  y.x_egr += noise();
  return y;
}

std::unique_ptr<Plant> LinearTestPlant::clone() const {
  return std::make_unique<LinearTestPlant>(*this);
}

SteadyState LinearTestPlant::steady(const PlantInputs& u) const {
  return {true, outputs_of(equilibrium(u), u)};
}

SteadyState SyntheticSteady::steady(const PlantInputs& u) const {
  const double vgt_closed = 1.0 - (u.u_vgt_pct - 20.0) / 80.0;  // 0 open .. 1 closed
  const double load = u.u_delta_mg / 100.0;
  SteadyState s;
  s.converged = true;
  PlantOutputs& y = s.y;
  const double p_bar =
      1.0 + 0.9 * (u.n_e_rpm / 1500.0) * std::sqrt(load) * (0.3 + 0.7 * vgt_closed * vgt_closed) -
      0.002 * u.u_egr_pct;
  y.x_egr = 0.5 * (1.0 - std::exp(-u.u_egr_pct / 30.0)) * (0.4 + 0.6 * vgt_closed);
  y.p_im_Pa = p_bar * 1e5;
  y.lambda_O = 1.1 * p_bar * (1.0 - y.x_egr) / load;
  y.p_em_Pa = (p_bar + 0.1 + 0.7 * vgt_closed * vgt_closed) * 1e5;
  y.omega_t_rad_s = 5000 + 8000 * (p_bar - 1.0);
  y.W_c_kg_s = 0.1 * p_bar;
  return s;
}

}  // namespace empc::grids::test
