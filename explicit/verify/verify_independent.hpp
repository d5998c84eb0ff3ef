#pragma once
// verify's check at points that do not come from the partition being verified: every active set
// of at most n rows is enumerated (mpqp/brute_force.hpp: its own KKT solve by an SVD, not the
// solver's), and at the Chebyshev centre of each one whose critical region has a non-zero ball
// the blob's first move is compared with CGAL's exact QP. A region the solver missed, or that
// the compile left out of the tree, is thus checked at its centre however thin it is (uniform
// samples never land in a sliver of radius 1e-7).
//
// Cost: C(m, <= n) small SVDs and float LPs per controller (130 for the shipped FB design,
// n = 3, m = 9) plus one exact QP per region; bounded by max_candidates (a controller with more
// candidate sets is skipped and counted).
#include <Eigen/Dense>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "mpqp/problem.hpp"

namespace empc::expl {

// A region of the enumeration whose centre the blob gets wrong.
struct IndependentMiss {
  std::vector<int> active;  // rows of the mpQP
  double radius = 0;       // Chebyshev radius, unit-box coordinates (as CompileOptions::min_radius)
  Eigen::VectorXd centre;  // theta
  double error = 0;
  Eigen::Vector2d explicit_u = Eigen::Vector2d::Zero(), qp_u = Eigen::Vector2d::Zero();
};

struct IndependentCheck {
  bool skipped = false;  // more candidate sets than max_candidates: not checked
  long candidates = 0;   // active sets enumerated
  long centres = 0;      // region centres checked
  long wrong = 0;        // of them, those where the error exceeds tol
  double max_error = 0;
  double min_radius = -1;  // smallest unit-box radius among the regions found (< 0: none)
  std::vector<IndependentMiss> misses;  // the wrong ones
};

// The exact first move at theta, the right-hand side formed exactly (mpqp::solve_qp_exact_at):
// empty when the QP is infeasible there; std::runtime_error when CGAL cannot answer (a solution on
// its box).
std::optional<Eigen::Vector2d> exact_first_move(const mpqp::Problem& problem,
                                                const Eigen::VectorXd& theta);

// The first move of the blob at theta.
using FirstMove = std::function<Eigen::Vector2d(const Eigen::VectorXd& theta)>;

IndependentCheck check_independent(const mpqp::Problem& problem, const FirstMove& blob, double tol,
                                   long max_candidates);

nlohmann::json independent_json(const IndependentCheck& check);

}  // namespace empc::expl
