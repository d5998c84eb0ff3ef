#pragma once
// The tolerances of the grid builder (grids/), each named once with the reason for its value
// (DAQP's include/constants.h is the model). Units are the model's (docs/conventions.md): bar,
// EGR fraction, actuator percent, mg of fuel, rpm. The engine model's own are in
// tools/engine/tolerances.hpp.

namespace empc::grids::tol {

// ---- Comparisons of computed values
// ---------------------------------------------------------------

// Slack of a comparison of a value built from a few floating-point steps (an interpolated fuel,
// a grid axis written to a file with 17 digits, u_ss against its limits) with a limit or a
// reference, relative or in the value's units (of order 1e-2 to 1e4): far above the roundoff such
// values carry, far below anything the engine or the calibration resolves.
inline constexpr double kRoundoffSlack = 1e-9;
// Two matrices of weights read from a file are the same (relative, Eigen's isApprox), and a
// weight matrix is symmetric (relative to 1 + its largest entry): a file written with 17 digits
// passes, a different weight does not.
inline constexpr double kSameWeights = 1e-12;
// An excitation bound counts as inside an actuator limit within this (percent or fraction):
// rounding of the bound's sum, so a level exactly at a limit is excited on both sides.
inline constexpr double kOnLimit = 1e-12;

// ---- Calibration (calibration.cpp, calibration_summary.cpp)
// ----------------------------------------

// A sampled steady state meets a constraint (each scaled to order 1: lambda, bar, rad/s ratios)
// within this, 100 times COBYLA's own constraint tolerance (kCobylaConstraint), so that a point
// COBYLA returns as feasible is counted so; lambda within this of its target is at the target.
inline constexpr double kCalibrationFeasible = 1e-4;
// COBYLA's constraint tolerance (the constraints are scaled to order 1).
inline constexpr double kCobylaConstraint = 1e-6;
// COBYLA stops when its steps are below this on the search box scaled to [0, 1]: about 1e-3 % of
// valve travel, far below anything an actuator resolves.
inline constexpr double kCobylaStep = 1e-5;
// A set-point's margin from a stop counts as forced below the wanted one when short by more than
// this (%): the rounding of the margin's arithmetic, not a calibration choice.
inline constexpr double kMarginForced = 1e-6;
// A margin is met for `grid show` when it is within this of the wanted one (%): COBYLA lands on a
// bound to about 1e-3 % of travel (kCobylaStep), far below anything an actuator resolves.
inline constexpr double kMarginMet = 1e-3;

// ---- Identification (identification.cpp, limits.cpp)
// ------------------------------------------------

// Rank threshold of the least-squares regressors (columns scaled to unit norm, relative to the
// largest pivot): a channel the excitation did not move gives a zero column and a zero
// coefficient, and nearly collinear channels below this are treated alike.
inline constexpr double kRegressorRank = 1e-10;
// An output does not move when its standard deviation is below this times its size (the size at
// least kOutputSizeFloor): then its fit is undefined.
inline constexpr double kStillOutput = 1e-9;
inline constexpr double kOutputSizeFloor = 1e-12;
// An output of variance below this (bar^2 or fraction^2) gets no weight in the output-error cost:
// it did not move in the record.
inline constexpr double kStillVariance = 1e-20;
// The smoke-limit fit's R^2 is undefined when lambda's variance is below this, relative to
// 1 + |lambda|^2: lambda did not vary in the record.
inline constexpr double kStillLambda = 1e-18;
// The model's spectral radius must stay below kStabilityMargin (a slow mode at the unit circle
// makes the free run drift and the DARE ill-posed); a least-squares start beyond it is scaled to
// kStartRadius before the output-error refinement.
inline constexpr double kStabilityMargin = 0.9995;
inline constexpr double kStartRadius = 0.995;
// Levenberg-Marquardt: the damping starts at kDampingStart, never falls below kDampingMin, and
// is applied to at least kDampingFloor times the largest diagonal entry of J'J (a parameter the
// record does not excite is damped too); the refinement has converged when a step improves the
// cost by less than kConverged, relative.
inline constexpr double kDampingStart = 1e-3;
inline constexpr double kDampingMin = 1e-9;
inline constexpr double kDampingFloor = 1e-12;
inline constexpr double kConverged = 1e-9;
// A divisor or determinant kept away from zero (I - A singular, a zero cost).
inline constexpr double kTinyScale = 1e-300;

}  // namespace empc::grids::tol
