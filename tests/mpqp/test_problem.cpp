#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.hpp"
#include "mpqp/problem.hpp"

using empc::mpqp::Problem;

namespace {

Problem small_problem() {
  Problem P;
  P.H = Eigen::Matrix2d{{2, 0.5}, {0.5, 1}};
  P.f = Eigen::Vector2d(1, -1);
  P.F = Eigen::Matrix2d::Identity();
  P.A = Eigen::Matrix2d::Identity();
  P.b = Eigen::Vector2d(1, 1);
  P.B = Eigen::Matrix2d::Zero();
  P.theta_lb = Eigen::Vector2d(-1, -1);
  P.theta_ub = Eigen::Vector2d(1, 1);
  P.name = "small";
  return P;
}

std::string load_error(const std::string& text) {
  try {
    empc::mpqp::problem_from_json(nlohmann::json::parse(text), "p.json");
  } catch (const empc::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Problem, JsonRoundTripIsExact) {
  const Problem P = small_problem();
  const Problem Q = empc::mpqp::problem_from_json(empc::mpqp::problem_to_json(P), "mem");
  EXPECT_EQ(P.H, Q.H);
  EXPECT_EQ(P.F, Q.F);
  EXPECT_EQ(P.theta_ub, Q.theta_ub);
  EXPECT_EQ(Q.name, "small");
}

TEST(Problem, RejectsIndefiniteAsymmetricAndMisshapenInput) {
  auto j = empc::mpqp::problem_to_json(small_problem());
  j["H"] = {{1, 0}, {0, -1}};
  EXPECT_NE(load_error(j.dump()).find("positive definite"), std::string::npos);
  j["H"] = {{1, 0.3}, {0, 1}};
  EXPECT_NE(load_error(j.dump()).find("symmetric"), std::string::npos);
  j = empc::mpqp::problem_to_json(small_problem());
  j["F"] = {{1, 0}};
  const std::string e = load_error(j.dump());
  EXPECT_NE(e.find("'F'"), std::string::npos) << e;
  EXPECT_NE(e.find("p.json"), std::string::npos) << e;
  j = empc::mpqp::problem_to_json(small_problem());
  j["theta_lb"] = {2, -1};
  EXPECT_NE(load_error(j.dump()).find("theta_lb <= theta_ub"), std::string::npos);
}

TEST(Problem, SaveWritesNothingForAnInvalidProblem) {
  const auto path = std::filesystem::temp_directory_path() / "empc_test_invalid_problem.json";
  std::filesystem::remove(path);
  Problem P = small_problem();
  P.H(0, 0) = -5;
  EXPECT_THROW(empc::mpqp::save_problem(P, path), empc::InputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}
