#include "explicit/formulate/point_model.hpp"

#include <cmath>
#include <numeric>

#include "common/error.hpp"
#include "explicit/tolerances.hpp"

namespace empc::expl {

namespace {

[[noreturn]] void bad(const PointModel& m, const std::string& key, const std::string& what) {
  throw InputError("point " + m.name + ": key '" + key + "': expected " + what);
}

void finite(const PointModel& m, const std::string& key, const Eigen::MatrixXd& M) {
  if (!M.allFinite()) bad(m, key, "finite numbers only");
}

// Symmetric and positive semidefinite (strict = positive definite), relative tolerance.
void definite(const PointModel& m, const std::string& key, const Eigen::Matrix2d& M, bool strict) {
  finite(m, key, M);
  const double scale = std::max(tol::kTinyScale, M.cwiseAbs().maxCoeff());
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > tol::kDefinite * scale)
    bad(m, key, "a symmetric matrix");
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(M).eigenvalues();
  if (strict ? !(ev.minCoeff() > tol::kDefinite * scale) : ev.minCoeff() < -tol::kDefinite * scale)
    bad(m, key,
        strict ? "a positive definite matrix (the QP must be strictly convex)"
               : "a positive semidefinite matrix");
}

}  // namespace

void set_state_box(PointModel& model, const Eigen::Vector2d& x_lo, const Eigen::Vector2d& x_hi) {
  model.C.resize(4, 2);
  model.C << 1, 0, 0, 1, -1, 0, 0, -1;
  model.d.resize(4);
  model.d << x_hi(0), x_hi(1), -x_lo(0), -x_lo(1);
  model.slack_scale.resize(0);
}

std::vector<int> block_lengths(const MpcDesign& design) {
  if (!design.blocking.lengths.empty()) return design.blocking.lengths;
  return std::vector<int>(static_cast<size_t>(std::max(design.N, 0)), 1);
}

std::vector<int> constrained_steps(const MpcDesign& design) {
  if (!design.constrained_steps.empty()) return design.constrained_steps;
  std::vector<int> all(static_cast<size_t>(std::max(design.N, 0)));
  std::iota(all.begin(), all.end(), 1);
  return all;
}

void validate(const PointModel& m) {
  finite(m, "A", m.A);
  finite(m, "B", m.B);
  finite(m, "x_ss", m.x_ss);
  finite(m, "u_ss", m.u_ss);
  finite(m, "u_min", m.u_min);
  finite(m, "u_max", m.u_max);
  for (int i = 0; i < 2; ++i) {
    if (!(m.u_min(i) < m.u_max(i))) bad(m, "u_min", "u_min < u_max in every entry");
    if (m.u_ss(i) < m.u_min(i) || m.u_ss(i) > m.u_max(i))
      bad(m, "u_ss", "a steady-state input within [u_min, u_max]");
  }
  if (m.C.cols() != 2) bad(m, "C", "a matrix with 2 columns (one per state)");
  if (m.d.size() != m.C.rows()) bad(m, "d", "one entry per row of C");
  finite(m, "C", m.C);
  finite(m, "d", m.d);
  if (m.slack_scale.size() != 0) {
    if (m.slack_scale.size() != m.C.rows()) bad(m, "slack_scale", "one entry per row of C");
    if (!m.slack_scale.allFinite() || !(m.slack_scale.minCoeff() > 0))
      bad(m, "slack_scale", "positive finite entries");
  }
  definite(m, "fb.Qe", m.fb.Qe, false);
  definite(m, "fb.R", m.fb.R, true);
  if (!(m.fb.mu > 0) || !std::isfinite(m.fb.mu)) bad(m, "fb.mu", "a positive slack weight");
  definite(m, "ff.Q", m.ff.Q, false);
  definite(m, "ff.R", m.ff.R, true);
  if (!(m.ff.mu > 0) || !std::isfinite(m.ff.mu)) bad(m, "ff.mu", "a positive slack weight");

  const MpcDesign& d = m.design;
  if (d.N < 1) bad(m, "design.N", "a horizon of at least 1 step");
  int sum = 0;
  for (int len : d.blocking.lengths) {
    if (len < 1) bad(m, "design.blocking", "block lengths of at least 1 step");
    sum += len;
  }
  if (sum > d.N)
    bad(m, "design.blocking",
        "block lengths summing to at most N = " + std::to_string(d.N) + ", got " +
            std::to_string(sum));
  int prev = 0;
  for (int j : d.constrained_steps) {
    if (j <= prev || j > d.N)
      bad(m, "design.constrained_steps",
          "strictly increasing steps within 1.." + std::to_string(d.N));
    prev = j;
  }

  const PhysicalRanges& r = m.ranges;
  for (const auto& [key, v] : {std::pair{"ranges.x_lo", r.x_lo},
                               {"ranges.x_hi", r.x_hi},
                               {"ranges.r_lo", r.r_lo},
                               {"ranges.r_hi", r.r_hi},
                               {"ranges.dx_max", r.dx_max}})
    finite(m, key, v);
  for (int i = 0; i < 2; ++i) {
    if (!(r.x_lo(i) < r.x_hi(i))) bad(m, "ranges.x_lo", "x_lo < x_hi in every entry");
    if (!(r.r_lo(i) <= r.r_hi(i))) bad(m, "ranges.r_lo", "r_lo <= r_hi in every entry");
    if (!(r.dx_max(i) > 0)) bad(m, "ranges.dx_max", "a positive largest 20 ms change");
  }
  if (!(r.ubar_margin >= 0) || !std::isfinite(r.ubar_margin))
    bad(m, "ranges.ubar_margin", "a non-negative margin");
}

}  // namespace empc::expl
