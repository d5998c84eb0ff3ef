#pragma once
// PNG plots of closed-loop runs (tools/plot, gnuplot): one run's signals, and the paper's
// overlays of the three schemes (Figs. 8 and 9: p_im and x_egr; EGR and VGT positions).
#include <filesystem>
#include <vector>

#include "tools/sim/closed_loop.hpp"

namespace empc::sim {

// p_im with its set-point, x_egr with its set-point, the commands with their feedforward, rho.
// `seconds` > 0: only the first `seconds`.
void plot_trace(const std::filesystem::path& png, const Trace& trace, double seconds = 0);

// Overlays: `tracking_png` p_im and x_egr (with the set-point), `inputs_png` u_egr and u_vgt.
void plot_overlay(const std::filesystem::path& tracking_png,
                  const std::filesystem::path& inputs_png, const std::vector<const Trace*>& traces,
                  double seconds = 0);

}  // namespace empc::sim
