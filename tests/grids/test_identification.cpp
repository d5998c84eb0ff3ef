// Identification of eq. 1 against a plant whose true matrices are known.
#include <gtest/gtest.h>

#include <cmath>

#include "grids/excitation.hpp"
#include "grids/identification.hpp"
#include "grids/limits.hpp"
#include "test_plants.hpp"

namespace g = empc::grids;
using empc::grids::test::LinearTestPlant;

namespace {

struct Experiment {
  g::OperatingPoint op;
  g::Record rec;
};

Experiment experiment(LinearTestPlant& plant, double n_e, double fuel, int samples,
                      unsigned seed = 7) {
  g::PlantInputs in;
  in.n_e_rpm = n_e;
  in.u_delta_mg = fuel;
  in.u_egr_pct = 35;
  in.u_vgt_pct = 55;
  const Eigen::Vector2d u_ss(in.u_egr_pct, in.u_vgt_pct);
  Experiment e;
  e.op.u_ss = u_ss;
  e.op.w_ss = fuel;
  e.op.x_ss = LinearTestPlant::equilibrium(in);
  g::ExcitationSettings s;
  const auto ex = g::make_excitation(u_ss, fuel, 0.02, samples, s, Eigen::Vector2d(0, 20),
                                     Eigen::Vector2d(100, 100), 300.0, seed);
  e.rec = g::run_experiment(plant, n_e, u_ss, fuel, ex, 0.02);
  return e;
}

}  // namespace

TEST(Identification, RecoversTheTrueMatricesOfALinearPlant) {
  for (double n_e : {500.0, 1250.0, 2000.0}) {
    LinearTestPlant plant;
    const auto e = experiment(plant, n_e, 120, 3000);
    const g::Identified id = g::identify(e.rec, e.op, 0, 2000);
    EXPECT_EQ(id.rank, 5);
    EXPECT_LT((id.model.A - LinearTestPlant::A_of(n_e)).cwiseAbs().maxCoeff(), 1e-8) << n_e;
    EXPECT_LT((id.model.B - LinearTestPlant::B_true()).cwiseAbs().maxCoeff(), 1e-10) << n_e;
    EXPECT_LT((id.model.B_f - LinearTestPlant::Bf_true()).cwiseAbs().maxCoeff(), 1e-10) << n_e;
    const g::Fit one = g::one_step_fit(id.model, e.op, e.rec, 2000, 3000);
    const g::Fit free = g::free_run_fit(id.model, e.op, e.rec, 2000, 3000);
    EXPECT_GT(one.p_im, 99.999);
    EXPECT_GT(one.x_egr, 99.999);
    EXPECT_GT(free.p_im, 99.999);
    EXPECT_GT(free.x_egr, 99.999);
  }
}

TEST(Identification, NoisyMeasurementsStillGiveAccurateModelsAndLowerFits) {
  LinearTestPlant plant(/*noise_std=*/2e-4, /*seed=*/3);
  const auto e = experiment(plant, 1000, 80, 6000);
  const g::Identified id = g::identify(e.rec, e.op, 0, 4500);
  // Output noise biases least squares slightly (errors in variables); the model must still be
  // close in simulation, which is what the free-run fit measures.
  EXPECT_LT((id.model.A - LinearTestPlant::A_of(1000)).cwiseAbs().maxCoeff(), 0.05);
  const g::Fit free = g::free_run_fit(id.model, e.op, e.rec, 4500, 6000);
  EXPECT_GT(free.p_im, 80);
  EXPECT_GT(free.x_egr, 80);
  EXPECT_LT(free.p_im, 99.99);  // noise cannot be predicted
}

TEST(Identification, FreeRunOfAWrongModelScoresBelowOneStep) {
  LinearTestPlant plant;
  const auto e = experiment(plant, 1500, 100, 2000);
  g::LinearModel wrong;
  wrong.A = LinearTestPlant::A_of(1500) * 0.9;  // too fast
  wrong.B = LinearTestPlant::B_true();
  wrong.B_f = LinearTestPlant::Bf_true();
  const g::Fit one = g::one_step_fit(wrong, e.op, e.rec, 0, 2000);
  const g::Fit free = g::free_run_fit(wrong, e.op, e.rec, 0, 2000);
  EXPECT_LT(free.p_im, one.p_im);
  EXPECT_LT(free.p_im, 95);
}

TEST(FitPercent, DefinedByTheFormula) {
  const std::vector<double> y{1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(g::fit_percent(y, y), 100.0);
  EXPECT_NEAR(g::fit_percent(y, {3, 3, 3, 3, 3}), 0.0, 1e-12);  // the mean predicts nothing
  // ||e|| = 1, ||y - mean|| = sqrt(10): 100 (1 - 1/sqrt(10)).
  EXPECT_NEAR(g::fit_percent(y, {1, 2, 4, 4, 5}), 100.0 * (1 - 1 / std::sqrt(10.0)), 1e-12);
  EXPECT_TRUE(std::isnan(g::fit_percent({2, 2, 2}, {2, 2, 2})));  // undefined, not 100 %
}

TEST(Identification, RejectsTooShortRanges) {
  LinearTestPlant plant;
  const auto e = experiment(plant, 1500, 100, 100);
  EXPECT_THROW(g::identify(e.rec, e.op, 0, 5), std::invalid_argument);
  EXPECT_THROW(g::identify(e.rec, e.op, 0, 101), std::invalid_argument);
}

TEST(Excitation, LevelsHoldsAndBoundsAsConfigured) {
  g::ExcitationSettings s;
  s.levels = 5;
  s.hold_min_s = 0.2;
  s.hold_max_s = 0.6;
  // u_egr at its lower limit: the perturbation must stay on the admissible side.
  const Eigen::Vector2d u_ss(0, 60);
  const auto ex = g::make_excitation(u_ss, 100, 0.02, 5000, s, Eigen::Vector2d(0, 20),
                                     Eigen::Vector2d(100, 100), 300.0, 11);
  ASSERT_EQ(ex.u.size(), 5000u);
  std::size_t changes = 0, run = 1;
  std::size_t min_run = 1000, max_run = 0;
  for (std::size_t k = 0; k < ex.u.size(); ++k) {
    EXPECT_GE(ex.u[k](0), 0.0);
    EXPECT_LE(std::abs(ex.u[k](1) - 60), s.amp_vgt_pct + 1e-12);
    EXPECT_LE(std::abs(ex.w[k] - 100), 100 * s.amp_fuel_rel + 1e-12);
    // Levels: multiples of amp / 2 away from the steady state.
    const double lv = (ex.u[k](1) - 60) / (s.amp_vgt_pct / 2);
    EXPECT_NEAR(lv, std::round(lv), 1e-9);
    if (k > 0) {
      if (ex.u[k](1) != ex.u[k - 1](1)) {
        ++changes;
        min_run = std::min(min_run, run);
        max_run = std::max(max_run, run);
        run = 1;
      } else {
        ++run;
      }
    }
  }
  EXPECT_GT(changes, 100u);
  EXPECT_GE(min_run, 10u);  // 0.2 s at 20 ms
  EXPECT_LE(max_run, 30u);  // 0.6 s
  double egr_moves = 0;
  for (const auto& u : ex.u) egr_moves += u(0);
  EXPECT_GT(egr_moves, 0.0);  // mirrored into the open side, not stuck at 0
  // Deterministic for a seed.
  const auto again = g::make_excitation(u_ss, 100, 0.02, 5000, s, Eigen::Vector2d(0, 20),
                                        Eigen::Vector2d(100, 100), 300.0, 11);
  EXPECT_EQ(again.u, ex.u);
}

TEST(Limits, SmokeRowIsTheAffineLambdaOfThePlant) {
  LinearTestPlant plant;
  const auto e = experiment(plant, 1200, 90, 1500);
  g::LimitSettings s;
  s.lambda_min = 1.2;
  s.p_im_max_bar = 3.0;
  const g::StateLimits lim = g::remap_limits(e.rec, e.op, 0, 1500, s);
  ASSERT_EQ(lim.C.rows(), 2);
  EXPECT_LT((lim.lambda_grad - LinearTestPlant::lambda_grad()).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(lim.lambda_r2, 1.0, 1e-9);
  // d - C x equals lambda(x, w_ss) - lambda_min for any x: the row is exactly the smoke limit.
  g::PlantInputs in;
  in.u_delta_mg = 90;
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(1.0, 0.05), Eigen::Vector2d(2.5, 0.4)}) {
    const double lambda = LinearTestPlant::outputs_of(x, in).lambda_O;
    EXPECT_NEAR(lim.d(0) - lim.C.row(0).dot(x), lambda - 1.2, 1e-8);
  }
  EXPECT_EQ(lim.C.row(1), Eigen::RowVector2d(1, 0));
  EXPECT_EQ(lim.d(1), 3.0);
  EXPECT_EQ(lim.names[0], "smoke_lambda");
}

TEST(Excitation, FuelAtFullLoadIsPerturbedDownwardOnly) {
  // At full load the engine clamps any extra fuel; a record showing it would be fiction.
  g::ExcitationSettings s;
  const double full = 250;
  const auto ex = g::make_excitation(Eigen::Vector2d(40, 60), full, 0.02, 3000, s,
                                     Eigen::Vector2d(0, 20), Eigen::Vector2d(100, 100), full, 5);
  double lowest = full;
  for (double w : ex.w) {
    EXPECT_LE(w, full);
    lowest = std::min(lowest, w);
  }
  EXPECT_NEAR(lowest, full * (1 - s.amp_fuel_rel), 1e-9);  // still excited, by the full amplitude
}

TEST(Identification, OutputErrorRefinementRecoversFromAnUnstableStart) {
  LinearTestPlant plant;
  const auto e = experiment(plant, 800, 100, 3000);
  g::LinearModel start;
  // The true model with its slow mode pushed outside the unit circle, as least squares can do
  // when the excitation does not show the static gain.
  start.A = LinearTestPlant::A_of(800);
  start.A *= 1.01 / g::spectral_radius(start.A);
  start.B = LinearTestPlant::B_true();
  start.B_f = LinearTestPlant::Bf_true();
  const g::Refined r = g::refine_output_error(start, e.op, e.rec, 0, 2000);
  EXPECT_LT(g::spectral_radius(r.model.A), 0.9995);
  EXPECT_GT(r.iterations, 0);
  const g::Fit free = g::free_run_fit(r.model, e.op, e.rec, 2000, 3000);
  EXPECT_GT(free.p_im, 99.0);
  EXPECT_GT(free.x_egr, 99.0);
}
