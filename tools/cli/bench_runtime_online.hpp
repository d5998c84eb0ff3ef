#pragma once
// The online counterparts of one runtime step, for the ratios of `empc bench runtime` (issue 7).
// Each is the runtime's own step (empc_step_with from the controller as it was before that step:
// the same cell, variants, theta, clamping, blend and combination) with the corners' first moves
// from an online QP in place of the blob's point location:
//   (a) the paper's online MPC: the LPV model interpolated at the step's rho, condensed with
//       N = 50 free moves and solved by the project's dense QP (mpqp::DenseQp), all of it inside
//       the step, as an ECU without the explicit build would have to do it;
//   (b) the explicit build's own blocked QP (the blob's design) at the corner nearest rho (the
//       largest bilinear weight) in the variant the step chose, condensed once offline and
//       warm-started from that QP's previous solve, solved without heap allocation
//       (LeanBlockedMpc, bench_runtime_lean_qp.hpp) as a lean online controller would.
// One QP per kind and step, whose move stands for every corner's: FB in every mode, and in FF MPC
// mode FF too. (a) solves at the nearest corner's theta_fb and at the corners' weighted mean
// theta_ff (theta_ff at rho's interpolated x_ss); (b) at the nearest corner's.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "empc/empc.h"
#include "explicit/formulate/online_mpc.hpp"
#include "explicit/formulate/point_from_grid.hpp"
#include "grids/grid.hpp"
#include "tools/cli/bench_runtime_lean_qp.hpp"
#include "tools/sim/online_grid.hpp"

namespace empc::cli::benchrt {

// One runtime step: its inputs and the controller before it (empc_ctrl is the caller's, copyable).
struct RuntimeStep {
  empc_inputs in;
  empc_ctrl before;
};

struct OnlineResult {
  bool ok = false;  // every QP of the step solved
  Eigen::Vector2d du0 = Eigen::Vector2d::Zero(), ut0 = Eigen::Vector2d::Zero();
  double solve_ns = 0;  // the QP solves alone (without interpolation, condensing, forming g, b)
  double step_ns = 0;   // (b): the whole step, the runtime's and the QPs' (theta, g, b, solves)
};

class OnlineSteps {
 public:
  // `formulation`: the blob's (its design, margins), for (b) and for the weights of both.
  OnlineSteps(const grids::Grid& grid, const expl::FormulationOptions& formulation);
  OnlineResult paper_step(const RuntimeStep& s);    // (a)
  OnlineResult blocked_step(const RuntimeStep& s);  // (b)
  void reset_warm_starts();
  // (b)'s solves so far: those its warm-start check settled, and those the dense QP did.
  std::pair<long, long> blocked_routes() const;
  long build_failures() const { return build_failures_; }
  const std::string& first_build_failure() const { return first_failure_; }

  // The QP of (b) at (node, slot, kind), built on first use; and (a)'s grid, models, warm starts.
  LeanBlockedMpc& blocked(std::size_t node, std::size_t slot, expl::MpcKind kind);
  const grids::Grid& grid() const { return grid_; }
  const sim::OnlineGrid& online() const { return online_; }
  std::vector<int>& paper_warm(expl::MpcKind kind) {
    return kind == expl::MpcKind::Fb ? warm_fb_ : warm_ff_;
  }

 private:
  const grids::Grid& grid_;
  sim::OnlineGrid online_;
  std::vector<std::unique_ptr<LeanBlockedMpc>> blocked_;  // by (node, slot, kind), built on use
  std::vector<int> warm_fb_, warm_ff_;  // (a)'s warm starts (its QP's shape never changes)
  long build_failures_ = 0;
  std::string first_failure_;
};

}  // namespace empc::cli::benchrt
