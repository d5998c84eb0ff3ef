#include "explicit/table_eval.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "common/error.hpp"
#include "empc/empc.h"

namespace empc::expl {

namespace {

// theta clamped onto c's box; NaN (from overflowing inputs) goes to the lower bound, as in the
// runtime. *moved says whether anything changed.
Eigen::VectorXd clamp_onto_box(const ExplicitController& c, const Eigen::VectorXd& theta,
                               bool* moved) {
  *moved = false;
  Eigen::VectorXd inside = theta;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (!(theta[i] >= c.theta_lb[i])) {
      inside[i] = c.theta_lb[i];
      *moved = true;
    } else if (theta[i] > c.theta_ub[i]) {
      inside[i] = c.theta_ub[i];
      *moved = true;
    }
  }
  return inside;
}

}  // namespace

Eigen::Vector2d evaluate_explicit(const ExplicitController& c, Eigen::VectorXd theta, bool* clamped,
                                  int* levels) {
  bool moved = false;
  const Eigen::VectorXd inside = clamp_onto_box(c, theta, &moved);
  if (clamped) *clamped = moved;
  int node = 0, steps = 0;
  while (true) {
    if (node < 0 || node >= static_cast<int>(c.nodes.size()) ||
        steps > static_cast<int>(c.nodes.size())) {
      throw InputError("explicit controller: tree: expected every path to end in a leaf");
    }
    const TreeNode& n = c.nodes[static_cast<std::size_t>(node)];
    if (n.left < 0 && n.right < 0) break;
    node = n.a.dot(inside) <= n.b ? n.left : n.right;
    ++steps;
  }
  if (levels) *levels += steps;
  const ExplicitLaw& law = c.laws.at(static_cast<std::size_t>(c.nodes[node].law));
  return law.K * inside + law.k;
}

TableController::TableController(const ControllerTable& table, CornerLaws* laws)
    : t_(table), laws_(laws) {
  reset();
}

Eigen::Vector2d TableController::corner_move(bool fb, std::size_t node, std::size_t slot,
                                             const ExplicitController& c,
                                             const Eigen::VectorXd& theta, double w, bool* clamped,
                                             int* levels) {
  if (!laws_) return evaluate_explicit(c, theta, clamped, levels);
  const Eigen::VectorXd inside = clamp_onto_box(c, theta, clamped);
  if (!(w > 0)) return Eigen::Vector2d::Zero();
  return fb ? laws_->fb(node, slot, inside) : laws_->ff(node, slot, inside);
}

void TableController::reset() {
  have_prev_ = false;
  last_mode_ = -1;
  x_prev_.setZero();
  u_ff_prev_.setZero();
  x_ff_.setZero();
  u_prev_ = t_.nodes.at(0).u_ss;
}

void TableController::reset_to(const Eigen::Vector2d& u) {
  reset();
  if (u.allFinite()) u_prev_ = u;
}

namespace {

// Cell index and position inside it along one axis; true if v lay outside the axis.
bool cell_of(const std::vector<double>& axis, double v, std::size_t* i, double* t) {
  const double lo = axis.front(), hi = axis.back();
  const bool outside = v < lo || v > hi;
  v = std::clamp(v, lo, hi);
  const auto above = std::upper_bound(axis.begin(), axis.end(), v);
  *i = std::min<std::size_t>(static_cast<std::size_t>(above - axis.begin()) - 1, axis.size() - 2);
  *t = std::clamp((v - axis[*i]) / (axis[*i + 1] - axis[*i]), 0.0, 1.0);
  return outside;
}

}  // namespace

TableStepOutput TableController::step(const TableStepInput& in) {
  TableStepOutput out;
  const int mode = static_cast<int>(in.mode);
  if (!in.x.allFinite() || !in.r.allFinite() || !std::isfinite(in.speed_rpm) ||
      !std::isfinite(in.fuel_mg)) {
    out.u = u_prev_;
    out.u_ff = u_ff_prev_;
    out.du0.setZero();
    out.flags = EMPC_F_BAD_INPUT;
    return out;
  }
  if (!have_prev_) {
    out.flags |= EMPC_F_FIRST_STEP;
    x_prev_ = in.x;
  }
  if (in.mode == FeedforwardMode::Mpc && (!have_prev_ || last_mode_ != mode)) x_ff_ = in.x;

  std::size_t i, j;
  double ts, tf;
  bool outside = cell_of(t_.speed_rpm, in.speed_rpm, &i, &ts);
  outside = cell_of(t_.fuel_mg, in.fuel_mg, &j, &tf) || outside;
  if (outside) out.flags |= EMPC_F_RHO_CLAMPED;
  const std::size_t nf = t_.fuel_mg.size();
  const std::array<std::size_t, 4> node = {i * nf + j, (i + 1) * nf + j, i * nf + j + 1,
                                           (i + 1) * nf + j + 1};
  const std::array<double, 4> w = {(1 - ts) * (1 - tf), ts * (1 - tf), (1 - ts) * tf, ts * tf};

  Eigen::Vector2d x_ss = Eigen::Vector2d::Zero(), u_ss = Eigen::Vector2d::Zero();
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero(), B = Eigen::Matrix2d::Zero();
  std::array<std::size_t, 4> variant{};
  for (int c = 0; c < 4; ++c) {
    const GridNodeTables& g = t_.nodes[node[c]];
    variant[c] = in.x[1] >= g.x_egr_split ? 1 : 0;
    if (w[c] > 0) {
      if (variant[c]) out.flags |= EMPC_F_VARIANT1;
      if (!g.feasible) out.flags |= EMPC_F_INFEASIBLE_NODE;
    }
    x_ss += w[c] * g.x_ss;
    u_ss += w[c] * g.u_ss;
    A += w[c] * g.A;
    B += w[c] * g.B;
  }

  out.u_ff.setZero();
  if (in.mode == FeedforwardMode::Lut) {
    out.u_ff = u_ss;
  } else if (in.mode == FeedforwardMode::Mpc) {
    for (int c = 0; c < 4; ++c) {
      const GridNodeTables& g = t_.nodes[node[c]];
      const std::size_t slot = std::min(variant[c], g.ff.size() - 1);
      Eigen::VectorXd theta(4);
      theta << x_ff_ - g.x_ss, in.r - g.x_ss;
      bool clamped = false;
      out.u_ff += w[c] * (g.u_ss + corner_move(false, node[c], slot, g.ff[slot], theta, w[c],
                                               &clamped, &out.levels));
      if (clamped) out.flags |= EMPC_F_THETA_FF_CLAMPED;
    }
  }
  const Eigen::Vector2d u_ff_prev = (!have_prev_ || last_mode_ != mode) ? out.u_ff : u_ff_prev_;
  const Eigen::Vector2d ubar = u_prev_ + out.u_ff - u_ff_prev;

  Eigen::VectorXd theta(8);
  theta << in.x - x_prev_, in.x - in.r, x_prev_, ubar;
  out.du0.setZero();
  for (int c = 0; c < 4; ++c) {
    const GridNodeTables& g = t_.nodes[node[c]];
    const std::size_t slot = std::min(variant[c], g.fb.size() - 1);
    bool clamped = false;
    out.du0 +=
        w[c] * corner_move(true, node[c], slot, g.fb[slot], theta, w[c], &clamped, &out.levels);
    if (clamped) out.flags |= EMPC_F_THETA_FB_CLAMPED;
  }
  const Eigen::Vector2d raw = ubar + out.du0;
  out.u = raw.cwiseMax(t_.u_min).cwiseMin(t_.u_max);
  if ((out.u.array() != raw.array()).any()) out.flags |= EMPC_F_U_CLAMPED;
  if (!out.u.allFinite() || !out.u_ff.allFinite() || !ubar.allFinite()) {
    // an overflow inside the step: hold, as the runtime does
    out.u = u_prev_;
    out.u_ff = u_ff_prev_;
    out.du0.setZero();
    out.flags |= EMPC_F_NUMERIC;
    return out;
  }

  if (in.mode == FeedforwardMode::Mpc) {
    x_ff_ = x_ss + A * (x_ff_ - x_ss) + B * (out.u_ff - u_ss);
    if (!x_ff_.allFinite()) {
      x_ff_ = in.x;
      out.flags |= EMPC_F_NUMERIC;
    }
  }
  x_prev_ = in.x;
  u_prev_ = out.u;
  u_ff_prev_ = out.u_ff;
  have_prev_ = true;
  last_mode_ = mode;
  return out;
}

}  // namespace empc::expl
