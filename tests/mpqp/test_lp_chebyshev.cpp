// The Chebyshev LP must return a ball its centre holds. Next to a sliver (Chebyshev radius 1e-12,
// rows parallel to 1e-12) the active-set steps of the float LP once lost feasibility and claimed
// a ball of radius 2.2e-7 in the intersection of the sliver and a neighbour, 4e-7 outside one of
// the sliver's rows: the partition check then reported 4 overlaps that were not there (issue 19,
// generator seed 6). The pair is kept as tests/mpqp/data/chebyshev_sliver_pair.json.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "mpqp/exact_lp.hpp"
#include "mpqp/lp.hpp"

using namespace empc::mpqp;

namespace {

struct Pair {
  Eigen::MatrixXd A;
  Eigen::VectorXd b, hint;
  int sliver_rows = 0;
};

Pair load_pair() {
  std::ifstream in(std::filesystem::path(EMPC_SOURCE_DIR) /
                   "tests/mpqp/data/chebyshev_sliver_pair.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  Pair p;
  const auto rows = j.at("A").get<std::vector<std::vector<double>>>();
  p.A.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c)
      p.A(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
  const auto b = j.at("b").get<std::vector<double>>();
  const auto h = j.at("hint").get<std::vector<double>>();
  p.b = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  p.hint = Eigen::Map<const Eigen::VectorXd>(h.data(), static_cast<Eigen::Index>(h.size()));
  p.sliver_rows = j.at("sliver_rows").get<int>();
  return p;
}

}  // namespace

TEST(ChebyshevLp, TheCentreHoldsTheRadiusNextToASliver) {
  const Pair p = load_pair();
  const Ball ball = chebyshev_ball(p.A, p.b, p.hint, 1.0);
  const double held = (p.b - p.A * ball.center).minCoeff();
  EXPECT_GE(held, ball.radius - 1e-12) << "radius " << ball.radius << " held " << held;
  // The intersection lies inside the sliver, whose own ball is of radius about 1e-12: the exact
  // LP says no ball of 1e-9 fits, and the float answer must not claim one.
  EXPECT_FALSE(exact_holds_ball_above(p.A, p.b, 1e-9, 1.0));
  EXPECT_LT(ball.radius, 1e-9);
  const Eigen::MatrixXd S = p.A.bottomRows(p.sliver_rows);
  const Eigen::VectorXd sb = p.b.tail(p.sliver_rows);
  const Ball sliver = chebyshev_ball(S, sb, p.hint, 1.0);
  EXPECT_TRUE(sliver.held);
  EXPECT_LT(sliver.radius, 1e-9);
}
