#pragma once
// The online counterparts of one runtime step, for the ratios of `empc bench runtime` (issue 7):
//   (a) the paper's online MPC: the LPV model interpolated at the step's rho, condensed with
//       N = 50 free moves and solved by the project's dense QP (mpqp::DenseQp), all of it inside
//       the step, as an ECU without the explicit build would have to do it;
//   (b) the explicit build's own blocked QP (the blob's design) at the grid node nearest rho,
//       condensed once offline and warm-started from that QP's previous solve, solved without
//       heap allocation (LeanBlockedMpc, bench_runtime_lean_qp.hpp) as a lean online controller
//       would.
// FB QP in every mode, and in FF MPC mode the FF QP too. Each is given the runtime's own step:
// its inputs and its state before the step (empc_get_state), from which theta is formed as the
// runtime forms it, so every online step answers the same question the timed explicit step did.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "empc/empc.h"
#include "explicit/online_mpc.hpp"
#include "explicit/point_from_grid.hpp"
#include "grids/grid.hpp"
#include "tools/cli/bench_runtime_lean_qp.hpp"
#include "tools/sim/online_grid.hpp"

namespace empc::cli::benchrt {

// One runtime step: its inputs and the runtime's state before it.
struct RuntimeStep {
  empc_inputs in;
  empc_state before;
};

struct OnlineResult {
  bool ok = false;  // every QP of the step solved
  Eigen::Vector2d du0 = Eigen::Vector2d::Zero(), ut0 = Eigen::Vector2d::Zero();
  double solve_ns = 0;  // the QP solves alone (without interpolation, condensing, forming g, b)
  double step_ns = 0;   // (b): the whole step from the inputs to the moves (node, theta, g, b, QPs)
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

 private:
  // The grid node nearest rho (the bilinear corner with the largest weight) and its tuning slot
  // for the measured x_egr (the runtime's variant rule).
  std::pair<int, int> node_slot(const empc_inputs& in) const;
  LeanBlockedMpc& blocked(int node, int slot, expl::MpcKind kind);

  const grids::Grid& grid_;
  sim::OnlineGrid online_;
  std::vector<std::unique_ptr<LeanBlockedMpc>> blocked_;  // by (node, slot, kind), built on use
  std::vector<int> warm_fb_, warm_ff_;  // (a)'s warm starts (its QP's shape never changes)
  long build_failures_ = 0;
  std::string first_failure_;
};

// theta as the runtime forms it for this step (docs/conventions.md).
Eigen::Vector2d step_ubar(const RuntimeStep& s, const Eigen::Vector2d& u_ff);
Eigen::Vector2d step_x_prev(const RuntimeStep& s);
Eigen::Vector2d step_x_ff(const RuntimeStep& s);

}  // namespace empc::cli::benchrt
