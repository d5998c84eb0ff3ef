#pragma once
// `empc verify`: proof that a controller blob is the MPC. For every grid point, tuning variant
// and kind (FB, FF), the blob's first move (computed by the C runtime's own evaluation,
// empc_eval_node) is compared with the online QP's first move of the same mpQP, which is rebuilt
// from the grid with the compile's design:
//   - at `samples` parameters drawn uniformly from the controller's box Theta, and
//   - at the Chebyshev centre of every critical region, when the compile cache holds them, and
//   - at points that do not come from the compiled partition: the Chebyshev centre of every
//     region of an independent enumeration of the active sets, against CGAL's exact QP
//     (verify_independent.hpp; on by default, bounded by independent_max_candidates).
// The regions the compile left out of the tree (their errors, from its manifest) are reported
// with the rest and fail the check when their error exceeds `tol`.
// The error of a move is |u_explicit - u_qp|_inf / max(1, |u_qp|_inf) (model units: percent for
// the inputs). A sample whose error exceeds `tol` is counted as uncovered: the tree always
// reaches a leaf, so a hole in the partition (or a wrongly located region) shows as a wrong move.
// Each uncovered sample is also classified: it is *steep* when the QP's own first move changes
// by at least the error within `resolution` (a fraction of the box's half-widths, along any one
// parameter) of it. There the law is near-discontinuous (a sliver with a slope of 1e6..1e7,
// docs/mpqp_degeneracy.md) and no point location that resolves to `resolution` can do better;
// the others are wrong moves away from such places.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "explicit/compile_grid.hpp"
#include "explicit/verify/verify_independent.hpp"

namespace empc::expl {

struct VerifyOptions {
  CompileOptions compile;  // the compile's design (formulation) and its cache (for the centres)
  // Cache keys of the compiled controllers by (point, variant, kind), from the compile's
  // manifest: the centres are looked up under them, so a blob stays verifiable by a later build
  // (whose own key, carrying its code hash, differs). Missing entries: the key of this build.
  std::map<std::tuple<int, int, int>, std::string> centre_keys;
  // The regions each controller's compile left out of its tree, from the manifest (same key).
  std::map<std::tuple<int, int, int>, std::vector<LeftOutRegion>> left_out;
  bool independent = true;                   // the check at the enumeration's centres
  long independent_max_candidates = 100000;  // per controller; larger problems are skipped
  long samples = 100000;                     // per controller
  double tol = 1e-8;
  double resolution = 1e-6;  // see above: the tree locates to side_tol 1e-7 of the unit box
  std::uint64_t seed = 1;
  unsigned threads = 0;
  bool quiet = false;
};

struct ControllerCheck {
  int point = 0, variant = 0;
  MpcKind kind = MpcKind::Fb;
  long samples = 0, infeasible = 0, uncovered = 0, centres = 0;
  long uncovered_steep = 0;  // of the uncovered, those where the QP's move is steep (see above)
  // Points where the double QP disagreed with the blob and the exact QP (right-hand side formed
  // exactly, mpqp::solve_qp_exact_at) was asked instead; its answer is the one judged.
  long double_qp_overruled = 0;
  double max_error = 0, float32_max_error = 0;
  double max_error_not_steep = 0;  // over samples and centres that are not steep
  // The float32 error where the QP's move does not change by as much within float32's rounding
  // of theta: what a float32 blob gets wrong beyond what float32 can resolve.
  double float32_max_error_not_steep = 0;
  // The worst parameter, its explicit and QP moves (empty when no parameter was checked).
  Eigen::VectorXd worst_theta;
  Eigen::Vector2d worst_explicit = Eigen::Vector2d::Zero(), worst_qp = Eigen::Vector2d::Zero();
  bool worst_steep = false;
  IndependentCheck independent;         // empty when the check is off
  std::vector<LeftOutRegion> left_out;  // from the compile's manifest
};

struct VerifyReport {
  int points = 0, controllers = 0;
  long samples = 0, infeasible = 0, uncovered = 0, uncovered_steep = 0;
  long double_qp_overruled = 0;
  long centres = 0, controllers_without_centres = 0;
  double max_error = 0, max_error_not_steep = 0;
  double float32_max_error = -1;  // < 0: no float32 blob given
  double float32_max_error_not_steep = -1;
  double seconds = 0;
  // The independent check (totals over the controllers; see verify_independent.hpp).
  bool independent = false;  // it ran
  long independent_centres = 0, independent_wrong = 0, independent_skipped = 0;
  double independent_max_error = 0;
  double independent_seconds = 0;  // CPU seconds summed over the controllers
  long left_out_regions = 0;
  double left_out_max_error = 0;
  std::vector<ControllerCheck> per_controller;
  bool ok(double tol) const {
    return uncovered == 0 && max_error <= tol && independent_wrong == 0 &&
           independent_max_error <= tol && left_out_max_error <= tol;
  }
  nlohmann::json to_json() const;
};

// `blob32` (optional, may be null) is the same compile in float32: its error is measured on the
// same parameters. Throws InputError when a blob is rejected by the runtime or does not match
// the grid (axes, point count).
VerifyReport verify_blob(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                         const std::vector<std::uint8_t>* blob32, const VerifyOptions& options);

}  // namespace empc::expl
