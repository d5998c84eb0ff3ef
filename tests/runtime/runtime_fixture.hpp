#pragma once
// Helpers shared by the runtime tests: run empc_step on a blob and the same step with the
// table's own trees as the corners' law (TableController) side by side on the same inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "empc/empc.h"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/verify/table_eval.hpp"

namespace empc::test {

inline empc_inputs to_c(const expl::TableStepInput& in) {
  empc_inputs c{};
  c.p_im = in.x[0];
  c.x_egr = in.x[1];
  c.speed = in.speed_rpm;
  c.fuel = in.fuel_mg;
  c.r_p_im = in.r[0];
  c.r_x_egr = in.r[1];
  c.mode = static_cast<int>(in.mode);
  return c;
}

// A closed-loop-like input sequence: rho drifts across (and a little beyond) the grid, the
// measurement follows the set-point with noise, the mode changes now and then.
class InputWalk {
 public:
  InputWalk(const expl::ControllerTable& t, std::uint64_t seed, bool switch_modes = true)
      : t_(t), rng_(seed), switch_modes_(switch_modes) {
    speed_ = t.speed_rpm.front();
    fuel_ = t.fuel_mg.front();
  }

  expl::TableStepInput next() {
    const double s0 = t_.speed_rpm.front(), s1 = t_.speed_rpm.back();
    const double f0 = t_.fuel_mg.front(), f1 = t_.fuel_mg.back();
    speed_ =
        std::clamp(speed_ + normal(0.02 * (s1 - s0)), s0 - 0.05 * (s1 - s0), s1 + 0.05 * (s1 - s0));
    fuel_ =
        std::clamp(fuel_ + normal(0.02 * (f1 - f0)), f0 - 0.05 * (f1 - f0), f1 + 0.05 * (f1 - f0));
    const double f = std::clamp((fuel_ - f0) / (f1 - f0), 0.0, 1.0);
    expl::TableStepInput in;
    in.speed_rpm = speed_;
    in.fuel_mg = fuel_;
    in.r = Eigen::Vector2d(1.0 + 1.5 * f, 0.35 - 0.25 * f);
    x_ = 0.8 * x_ + 0.2 * in.r + Eigen::Vector2d(normal(0.05), normal(0.01));
    in.x = x_;
    if (switch_modes_ && std::uniform_int_distribution<int>(0, 99)(rng_) == 0) {
      mode_ = static_cast<expl::FeedforwardMode>(std::uniform_int_distribution<int>(0, 2)(rng_));
    }
    in.mode = mode_;
    return in;
  }

  void set_mode(expl::FeedforwardMode m) { mode_ = m; }

 private:
  double normal(double sd) { return std::normal_distribution<double>(0, sd)(rng_); }

  const expl::ControllerTable& t_;
  std::mt19937_64 rng_;
  bool switch_modes_;
  double speed_, fuel_;
  Eigen::Vector2d x_{1.2, 0.3};
  expl::FeedforwardMode mode_ = expl::FeedforwardMode::Mpc;
};

inline empc_ctrl init_or_fail(const std::vector<std::uint8_t>& blob) {
  empc_ctrl c;
  const empc_status s = empc_init(&c, blob.data(), blob.size());
  EXPECT_EQ(s, EMPC_OK) << empc_status_name(s);
  return c;
}

// The blob's little-endian uint32 at byte `at`, read and written (forged-blob tests).
inline std::uint32_t get(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(b[at + i]) << (8 * i);
  return v;
}

inline void set(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = std::uint8_t(v >> (8 * i));
}

}  // namespace empc::test
