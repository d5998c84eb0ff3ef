#pragma once
// What move blocking costs in closed loop (issue item 7): each candidate design's online MPC
// (which the explicit controller of that design reproduces exactly) against the paper's
// unblocked online MPC, at one grid point with its LPV model as the plant. Regions and bytes of
// each design come from the explicit build and are joined to these rows by the compiler.
#include <string>
#include <vector>

#include "explicit/formulate/point_loop.hpp"
#include "explicit/formulate/point_model.hpp"

namespace empc::expl {

struct BlockingStudyRow {
  MpcDesign design;
  std::string label;  // e.g. "blocks 1,2,4 / steps 1,5,10,50"
  int n = 0, m = 0;   // FB mpQP size (p = 8)
  double tracking_cost = 0;
  double relative_cost = 0;  // tracking_cost / unblocked cost - 1
  int failures = 0;          // steps whose QP failed
  double fb_solve_us = 0;    // mean wall time of one FB QP solve, microseconds
};

// A short text for a design: its block lengths and constrained steps.
std::string design_label(const MpcDesign& design);

// Row 0 is the reference, the unblocked design (N free moves, state limits at every step); the
// others follow `designs` in order. `ff_mpc` selects the FF MPC (with the same design) as
// feedforward, otherwise the LUT FF (u_ff = u_ss).
std::vector<BlockingStudyRow> blocking_study(const PointModel& model,
                                             const std::vector<MpcDesign>& designs,
                                             const PointLoopScenario& scenario, bool ff_mpc);

}  // namespace empc::expl
