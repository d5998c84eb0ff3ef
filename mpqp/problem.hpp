#pragma once
// The canonical multiparametric QP:
//   min_z 1/2 z'Hz + (f + F theta)'z   s.t.  A z <= b + B theta,   theta_lb <= theta <= theta_ub,
// with H symmetric positive definite. n = dim z, m = rows of A, p = dim theta.
#include <Eigen/Dense>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace empc::mpqp {

struct Problem {
  Eigen::MatrixXd H;                   // n x n
  Eigen::VectorXd f;                   // n
  Eigen::MatrixXd F;                   // n x p
  Eigen::MatrixXd A;                   // m x n
  Eigen::VectorXd b;                   // m
  Eigen::MatrixXd B;                   // m x p
  Eigen::VectorXd theta_lb, theta_ub;  // p
  std::string name;

  int n() const { return static_cast<int>(H.rows()); }
  int m() const { return static_cast<int>(A.rows()); }
  int p() const { return static_cast<int>(theta_lb.size()); }
};

// Checks dimensions, finiteness, symmetry (relative 1e-10) and positive definiteness of H and
// theta_lb <= theta_ub. Throws InputError "<source>: key '<k>': expected ..." on the first fault.
void validate(const Problem& problem, const std::string& source);

// JSON in the canonical form (matrices as lists of rows); validated.
Problem problem_from_json(const nlohmann::json& j, const std::string& source);
nlohmann::json problem_to_json(const Problem& problem);
Problem load_problem(const std::filesystem::path& path);
// Validates first, then writes atomically: nothing is written for an invalid problem.
void save_problem(const Problem& problem, const std::filesystem::path& path);

}  // namespace empc::mpqp
