// The static-gain prior of the identification: the gain measured from steady states, the
// gain-constrained least squares, and the output-error refinement with the prior, against a plant
// whose true matrices (hence true static gain (I - A)^-1 [B B_f]) are known.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/error.hpp"
#include "grids/excitation.hpp"
#include "grids/grid_config.hpp"
#include "grids/identification.hpp"
#include "grids/static_gain.hpp"
#include "test_plants.hpp"

namespace g = empc::grids;
using empc::grids::test::LinearTestPlant;

namespace {

Eigen::Matrix<double, 2, 3> true_gain(double n_e) {
  g::LinearModel m;
  m.A = LinearTestPlant::A_of(n_e);
  m.B = LinearTestPlant::B_true();
  m.B_f = LinearTestPlant::Bf_true();
  // Independent of static_gain_of: solve (I - A) G = [B B_f] column by column.
  Eigen::Matrix<double, 2, 3> Bb;
  Bb << m.B, m.B_f;
  return (Eigen::Matrix2d::Identity() - m.A).fullPivLu().solve(Bb);
}

struct Experiment {
  g::OperatingPoint op;
  g::Record rec;
};

Experiment experiment(g::Plant& plant, double n_e, double fuel, int samples,
                      const g::ExcitationSettings& s, unsigned seed) {
  g::PlantInputs in;
  in.n_e_rpm = n_e;
  in.u_delta_mg = fuel;
  in.u_egr_pct = 35;
  in.u_vgt_pct = 55;
  Experiment e;
  e.op.u_ss = Eigen::Vector2d(in.u_egr_pct, in.u_vgt_pct);
  e.op.w_ss = fuel;
  e.op.x_ss = LinearTestPlant::equilibrium(in);
  const auto ex = g::make_excitation(e.op.u_ss, fuel, 0.02, samples, s, Eigen::Vector2d(0, 20),
                                     Eigen::Vector2d(100, 100), 300.0, seed);
  e.rec = g::run_experiment(plant, n_e, e.op.u_ss, fuel, ex, 0.02);
  return e;
}

double max_abs(const Eigen::MatrixXd& m) {
  return m.cwiseAbs().maxCoeff();
}

}  // namespace

TEST(StaticGain, SecantOfALinearPlantIsItsTrueGain) {
  LinearTestPlant plant;
  const Eigen::Vector3d amp(4, 4, 4);
  const g::StaticGain sg =
      g::measure_static_gain(plant, 1100, Eigen::Vector2d(35, 55), 100, amp, Eigen::Vector2d(0, 20),
                             Eigen::Vector2d(100, 100), 300);
  EXPECT_EQ(sg.solves, 6);
  EXPECT_LT(max_abs(sg.G - true_gain(1100)), 1e-9);
  EXPECT_NEAR(sg.step(0), 8, 1e-12);  // +-4 % about 35 %: two-sided
  EXPECT_NEAR(sg.step(2), 8, 1e-12);
}

TEST(StaticGain, OneSidedOnAnInputLimitAndAtFullLoad) {
  LinearTestPlant plant;
  // VGT on its 20 % limit, fuel at its 100 mg full load: the excitation is mirrored into the
  // admissible side, and the secant covers that side only.
  const g::StaticGain sg =
      g::measure_static_gain(plant, 900, Eigen::Vector2d(35, 20), 100, Eigen::Vector3d(4, 4, 4),
                             Eigen::Vector2d(0, 20), Eigen::Vector2d(100, 100), 100);
  EXPECT_NEAR(sg.step(1), 4, 1e-12);
  EXPECT_NEAR(sg.step(2), 4, 1e-12);
  EXPECT_LT(max_abs(sg.G - true_gain(900)), 1e-9);  // linear: any secant is the gain
}

TEST(StaticGain, OfAModelMatchesItsSimulatedEquilibrium) {
  g::LinearModel m;
  m.A = LinearTestPlant::A_of(1600);
  m.B = LinearTestPlant::B_true();
  m.B_f = LinearTestPlant::Bf_true();
  const g::OperatingPoint op{Eigen::Vector2d(1.5, 0.2), Eigen::Vector2d(30, 50), 100};
  Eigen::Vector2d x = op.x_ss;
  const Eigen::Vector2d du(1.0, -2.0);
  const double dw = 3.0;
  for (int k = 0; k < 5000; ++k) x = m.step(op, x, op.u_ss + du, op.w_ss + dw);
  const Eigen::Vector3d v(du(0), du(1), dw);
  EXPECT_LT((x - op.x_ss - g::static_gain_of(m) * v).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(GainPrior, ConstrainedLeastSquaresRecoversTheTruePlantExactly) {
  LinearTestPlant plant;
  g::ExcitationSettings s;
  const auto e = experiment(plant, 1300, 120, 3000, s, 11);
  const g::LinearModel m = g::identify_gain_constrained(e.rec, e.op, 0, 2000, true_gain(1300));
  EXPECT_LT(max_abs(m.A - LinearTestPlant::A_of(1300)), 1e-8);
  EXPECT_LT(max_abs(m.B - LinearTestPlant::B_true()), 1e-10);
  EXPECT_LT(max_abs(m.B_f - LinearTestPlant::Bf_true()), 1e-10);
}

// Noisy, short records whose holds rarely settle: the transient data alone pin the static gain
// poorly; with the measured gain as prior the identified model is closer to the truth and
// predicts held-out data of the same plant better. Checked over several seeds (not one lucky
// record).
TEST(GainPrior, NoisyShortRecordsGiveBetterModelsWithThePrior) {
  g::ExcitationSettings s;
  s.hold_min_s = 0.04;
  s.hold_max_s = 0.3;  // shorter than the slow mode's settling
  const double n_e = 700;
  const Eigen::Matrix<double, 2, 3> G = true_gain(n_e);
  int better_gain = 0, better_params = 0, better_fit = 0;
  double sum_fit_prior = 0, sum_fit_plain = 0;
  const int seeds = 6;
  for (int seed = 1; seed <= seeds; ++seed) {
    LinearTestPlant plant(/*noise_std=*/1e-3, /*seed=*/static_cast<unsigned>(seed));
    const auto e = experiment(plant, n_e, 120, 3500, s, static_cast<unsigned>(100 + seed));
    const g::Identified ls = g::identify(e.rec, e.op, 0, 500);
    const g::Refined plain = g::refine_output_error(ls.model, e.op, e.rec, 0, 500);
    g::GainPrior prior;
    prior.G = G;
    prior.amp = Eigen::Vector3d(s.amp_egr_pct, s.amp_vgt_pct, s.amp_fuel_rel * 120);
    const g::PriorIdentified with = g::identify_with_gain_prior(ls, e.op, e.rec, 0, 500, prior);
    const g::LinearModel& mp = with.refined.model;
    const auto err = [&](const g::LinearModel& m) {
      Eigen::Matrix<double, 2, 5> d;
      d << m.A - LinearTestPlant::A_of(n_e), (m.B - LinearTestPlant::B_true()) * 4,
          (m.B_f - LinearTestPlant::Bf_true()) * 4.8;  // B scaled by the input amplitudes
      return d.norm();
    };
    better_gain += max_abs(g::static_gain_of(mp) - G) < max_abs(g::static_gain_of(plain.model) - G);
    better_params += err(mp) < err(plain.model);
    const g::Fit fp = g::free_run_fit(mp, e.op, e.rec, 500, 3500);
    const g::Fit f0 = g::free_run_fit(plain.model, e.op, e.rec, 500, 3500);
    better_fit += std::min(fp.p_im, fp.x_egr) > std::min(f0.p_im, f0.x_egr);
    sum_fit_prior += std::min(fp.p_im, fp.x_egr);
    sum_fit_plain += std::min(f0.p_im, f0.x_egr);
    EXPECT_LT(g::spectral_radius(mp.A), 0.9995);
  }
  EXPECT_EQ(better_gain, seeds);
  EXPECT_GE(better_params, seeds - 1);
  EXPECT_GE(better_fit, seeds / 2 + 1);  // most records, and on average
  EXPECT_GT(sum_fit_prior, sum_fit_plain);
}

TEST(GainPrior, TheWeightTradesTheDataAgainstThePrior) {
  // Noise-free, well-excited data of a linear plant identify it exactly; a prior off by a factor
  // of 2 pulls the model's gain toward it the more, the larger its weight, and with weight 0 the
  // refinement keeps the exact model.
  LinearTestPlant plant;
  g::ExcitationSettings s;
  const auto e = experiment(plant, 1500, 100, 6000, s, 5);
  const g::Identified ls = g::identify(e.rec, e.op, 0, 6000);
  const Eigen::Matrix<double, 2, 3> G = true_gain(1500);
  g::GainPrior prior;
  prior.G = 2.0 * G;
  prior.amp = Eigen::Vector3d(4, 4, 4);
  double last_to_truth = -1, last_to_prior = 1e300, last_fit = 101;
  for (double weight : {0.0, 0.01, 0.1, 1.0}) {
    prior.weight = weight;
    const g::PriorIdentified with = g::identify_with_gain_prior(ls, e.op, e.rec, 0, 6000, prior);
    const Eigen::Matrix<double, 2, 3> Gm = g::static_gain_of(with.refined.model);
    const double to_truth = (Gm - G).norm(), to_prior = (Gm - prior.G).norm();
    const g::Fit f = g::free_run_fit(with.refined.model, e.op, e.rec, 0, 6000);
    if (weight == 0) {
      EXPECT_LT(to_truth, 1e-6 * G.norm());
      EXPECT_GT(f.p_im, 99.99);
    }
    EXPECT_GT(to_truth, last_to_truth) << weight;
    EXPECT_LT(to_prior, last_to_prior) << weight;
    EXPECT_LT(std::min(f.p_im, f.x_egr), last_fit) << weight;
    last_to_truth = to_truth;
    last_to_prior = to_prior;
    last_fit = std::min(f.p_im, f.x_egr);
  }
}

TEST(GridConfig, MarginsWiderThanHalfTheTravelAreRejected) {
  std::ifstream in(EMPC_SOURCE_DIR "/data/config/grid.json");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "\"margin_pct\": [";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find(']', at);
  text.replace(at, end - at + 1, "\"margin_pct\": [10, 45]");  // 2 x 45 > the VGT's 80 % travel
  const auto path = std::filesystem::temp_directory_path() / "empc_test_gain_prior_bad.json";
  {
    std::ofstream out(path);
    out << text;
  }
  try {
    (void)g::load_grid_config(path);
    ADD_FAILURE() << "margins wider than half the actuator travel were accepted";
  } catch (const empc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("margin_pct"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}
