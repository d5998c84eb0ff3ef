#pragma once
// `empc verify`: proof that a controller blob is the MPC. For every grid point, tuning variant
// and kind (FB, FF), the blob's first move (computed by the C runtime's own evaluation,
// empc_eval_node) is compared with the online QP's first move of the same mpQP, which is rebuilt
// from the grid with the compile's design:
//   - at `samples` parameters drawn uniformly from the controller's box Theta, and
//   - at the Chebyshev centre of every critical region, when the compile cache holds them.
// The error of a move is |u_explicit - u_qp|_inf / max(1, |u_qp|_inf) (model units: percent for
// the inputs). A sample whose error exceeds `tol` is counted as uncovered: the tree always
// reaches a leaf, so a hole in the partition (or a wrongly located region) shows as a wrong move.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "explicit/compile_grid.hpp"

namespace empc::expl {

struct VerifyOptions {
  CompileOptions compile;  // the compile's design (formulation) and its cache (for the centres)
  long samples = 100000;   // per controller
  double tol = 1e-8;
  std::uint64_t seed = 1;
  unsigned threads = 0;
  bool quiet = false;
};

struct ControllerCheck {
  int point = 0, variant = 0;
  MpcKind kind = MpcKind::Fb;
  long samples = 0, infeasible = 0, uncovered = 0, centres = 0;
  double max_error = 0, float32_max_error = 0;
};

struct VerifyReport {
  int points = 0, controllers = 0;
  long samples = 0, infeasible = 0, uncovered = 0;
  long centres = 0, controllers_without_centres = 0;
  double max_error = 0;
  double float32_max_error = -1;  // < 0: no float32 blob given
  double seconds = 0;
  std::vector<ControllerCheck> per_controller;
  bool ok(double tol) const { return uncovered == 0 && max_error <= tol; }
  nlohmann::json to_json() const;
};

// `blob32` (optional, may be null) is the same compile in float32: its error is measured on the
// same parameters. Throws InputError when a blob is rejected by the runtime or does not match
// the grid (axes, point count).
VerifyReport verify_blob(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                         const std::vector<std::uint8_t>* blob32, const VerifyOptions& options);

}  // namespace empc::expl
