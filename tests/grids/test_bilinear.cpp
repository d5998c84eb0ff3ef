#include <gtest/gtest.h>

#include <cmath>

#include "grids/bilinear.hpp"

using empc::grids::bilinear;

namespace {

const std::vector<double> kSpeed{500, 800, 1200, 2000};
const std::vector<double> kFuel{10, 50, 250};

// f(x, y) = 3 + 2x - y + 0.01 x y: bilinear, so the interpolant reproduces it exactly.
double f(double x, double y) {
  return 3 + 2 * x - y + 0.01 * x * y;
}

std::vector<double> table() {
  std::vector<double> v;
  for (double s : kSpeed)
    for (double q : kFuel) v.push_back(f(s, q));
  return v;
}

}  // namespace

TEST(Bilinear, ExactAtNodesAndForBilinearFunctions) {
  const auto v = table();
  for (double s : kSpeed)
    for (double q : kFuel) EXPECT_DOUBLE_EQ(bilinear(kSpeed, kFuel, v, s, q), f(s, q));
  for (double s : {612.5, 1000.0, 1999.0})
    for (double q : {11.0, 49.0, 200.0})
      EXPECT_NEAR(bilinear(kSpeed, kFuel, v, s, q), f(s, q), 1e-9);
}

TEST(Bilinear, ClampsOutsideTheGridAndFlagsIt) {
  const auto v = table();
  EXPECT_DOUBLE_EQ(bilinear(kSpeed, kFuel, v, 100, 500), f(500, 250));
  EXPECT_TRUE(empc::grids::bilinear_cell(kSpeed, kFuel, 3000, 20).clamped);
  EXPECT_FALSE(empc::grids::bilinear_cell(kSpeed, kFuel, 700, 20).clamped);
  EXPECT_TRUE(empc::grids::bilinear_cell(kSpeed, kFuel, NAN, 20).clamped);
}

TEST(Bilinear, WeightsAreConvex) {
  const auto c = empc::grids::bilinear_cell(kSpeed, kFuel, 1100, 170);
  double sum = 0;
  for (double w : c.w) {
    EXPECT_GE(w, 0.0);
    sum += w;
  }
  EXPECT_NEAR(sum, 1.0, 1e-15);
  EXPECT_EQ(c.i, 1);
  EXPECT_EQ(c.j, 1);
}
