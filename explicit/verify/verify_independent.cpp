#include "explicit/verify/verify_independent.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/error.hpp"
#include "mpqp/brute_force.hpp"
#include "mpqp/exact_qp.hpp"
#include "mpqp/qp_dense.hpp"
#include "mpqp/tolerances.hpp"

namespace empc::expl {
namespace {

// The exact first move at theta; the dense QP when CGAL cannot answer (an unbounded box).
bool reference_move(const mpqp::Problem& q, const Eigen::VectorXd& theta, Eigen::Vector2d& out) {
  try {
    const std::optional<Eigen::Vector2d> m = exact_first_move(q, theta);
    if (!m) return false;
    out = *m;
    return true;
  } catch (const std::runtime_error&) {
    const mpqp::QpResult r = mpqp::DenseQp(q.H, q.A).solve(q.f + q.F * theta, q.b + q.B * theta);
    if (r.status != mpqp::QpStatus::Optimal) return false;
    out = r.z.head<2>();
    return true;
  }
}

}  // namespace

std::optional<Eigen::Vector2d> exact_first_move(const mpqp::Problem& q,
                                                const Eigen::VectorXd& theta) {
  const mpqp::ExactQpResult r = mpqp::solve_qp_exact_at(q.H, q.f, q.F, q.A, q.b, q.B, theta);
  if (r.status != mpqp::QpStatus::Optimal) return std::nullopt;
  return Eigen::Vector2d(r.z.head<2>());
}

IndependentCheck check_independent(const mpqp::Problem& q, const FirstMove& blob, double tol,
                                   long max_candidates) {
  IndependentCheck out;
  mpqp::BruteForceBalls balls;
  try {
    // The solver's own radius threshold (SolverOptions::min_radius), so that any region the
    // solver could have kept is checked.
    balls = mpqp::enumerate_region_balls(q, mpqp::tol::kMinRadius, -1, max_candidates, 1);
  } catch (const InputError&) {  // more candidate sets than allowed
    out.skipped = true;
    return out;
  }
  out.candidates = balls.candidates;
  for (const mpqp::BruteForceBall& region : balls.regions) {
    out.min_radius = out.min_radius < 0 ? region.radius : std::min(out.min_radius, region.radius);
    Eigen::Vector2d ref = Eigen::Vector2d::Zero();
    if (!reference_move(q, region.centre, ref)) continue;
    ++out.centres;
    const Eigen::Vector2d u = blob(region.centre);
    const double e = (u - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
    out.max_error = std::max(out.max_error, e);
    if (e <= tol) continue;
    ++out.wrong;
    out.misses.push_back({region.active, region.radius, region.centre, e, u, ref});
  }
  return out;
}

nlohmann::json independent_json(const IndependentCheck& c) {
  nlohmann::json misses = nlohmann::json::array();
  for (const IndependentMiss& m : c.misses)
    misses.push_back(
        {{"active", m.active},
         {"radius", m.radius},
         {"centre", std::vector<double>(m.centre.data(), m.centre.data() + m.centre.size())},
         {"error", m.error},
         {"explicit", {m.explicit_u(0), m.explicit_u(1)}},
         {"qp", {m.qp_u(0), m.qp_u(1)}}});
  return {{"skipped", c.skipped},
          {"candidates", c.candidates},
          {"centres", c.centres},
          {"wrong", c.wrong},
          {"max_error", c.max_error},
          {"min_radius", c.min_radius < 0 ? nlohmann::json(nullptr) : nlohmann::json(c.min_radius)},
          {"misses", misses}};
}

}  // namespace empc::expl
