#pragma once
// Tuning regions (paper, Sec. III-A): operating points are grouped into seven regions over
// (engine speed, fuel, x_egr) and every point of a region shares the FB MPC weights (Q_e, R) and
// the FF MPC weights (Q_ff, R_ff). A region is a box; speed and fuel bounds are half-open
// [lo, hi) so that every (speed, fuel) lies in exactly one column of regions, and the x_egr bounds
// split a column further.
//
// A point whose set-point x_egr lies within `boundary_band` of an x_egr boundary needs the
// controllers of both neighbouring regions (the measured x_egr decides at run time which one
// applies), so it lists every region whose x_egr range meets [x_egr - band, x_egr + band].
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace empc {
class JsonReader;
}

namespace empc::grids {

struct TuningWeights {
  Eigen::Matrix2d Q_e = Eigen::Matrix2d::Identity(), R = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d Q_ff = Eigen::Matrix2d::Identity(), R_ff = Eigen::Matrix2d::Identity();
};

struct TuningRegion {
  std::string name;
  double n_e_lo = 0, n_e_hi = 0;      // rpm, [lo, hi)
  double fuel_lo = 0, fuel_hi = 0;    // mg, [lo, hi)
  double x_egr_lo = 0, x_egr_hi = 0;  // fraction, [lo, hi)
  TuningWeights weights;
};

struct TuningConfig {
  std::vector<TuningRegion> regions;  // exactly seven
  double boundary_band = 0.02;        // x_egr distance that makes a point need both variants
};

// One controller variant a grid point needs: the region and the x_egr interval it serves.
struct TuningVariant {
  int region = -1;
  double x_egr_lo = 0, x_egr_hi = 0;
};

// Reads {"boundary_band": .., "regions": [{name, n_e_rpm: [lo, hi], fuel_mg: [lo, hi],
// x_egr: [lo, hi], Q_e, R, Q_ff, R_ff}, ...]} and checks it: seven regions, positive definite
// weights, and the regions tile the box they span without gaps or overlaps (checked on a fine
// sample of the box). Throws InputError naming the key.
TuningConfig read_tuning_config(const JsonReader& reader);

// The four weights of one region object: Q_e and Q_ff symmetric positive semidefinite, R and R_ff
// symmetric positive definite. InputError naming the key otherwise.
TuningWeights read_tuning_weights(const JsonReader& reader);

// The region containing (n_e, fuel, x_egr); points outside the regions' span are clamped onto it.
int region_of(const TuningConfig& config, double n_e_rpm, double fuel_mg, double x_egr);

// The variants a point with set-point x_egr needs: the region containing it first, then any other
// region of the same (speed, fuel) column whose x_egr range lies within the band.
std::vector<TuningVariant> tuning_variants(const TuningConfig& config, double n_e_rpm,
                                           double fuel_mg, double x_egr);

}  // namespace empc::grids
