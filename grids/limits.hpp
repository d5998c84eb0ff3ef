#pragma once
// Engine limits remapped onto the model states as C x <= d (x = [p_im bar, x_egr]) per point.
//
// Smoke limit. lambda_O = W_ei X_Oim / (W_f AFs X_Oc): at fixed speed and fuel it depends on the
// air path through p_im (W_ei ~ eta_vol(p_im) p_im) and the intake oxygen fraction, which the EGR
// rate sets. Around an operating point it is close to affine in (p_im, x_egr) (rising with p_im,
// falling with x_egr), so we fit
//     lambda_k ~ c0 + g' (x_k - x_ss) + h (w_k - w_ss)
// by least squares on the identification transient (the fuel term takes out the direct effect of
// the fuel perturbation, which is not a state), and at the point's fuel lambda >= lambda_min reads
//     -g' x <= c0 - lambda_min - g' x_ss.
// The row is left in lambda units (a violation of 1 is one unit of lambda), so a soft-constraint
// slack treats it like the boost row below, whose unit is 1 bar.
//
// Boost limit: p_im <= p_im_max is already a state bound: [1 0] x <= p_im_max.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "grids/excitation.hpp"
#include "grids/grid_config.hpp"
#include "grids/identification.hpp"

namespace empc::grids {

struct StateLimits {
  Eigen::MatrixXd C;  // rows: "smoke_lambda", "p_im_max"
  Eigen::VectorXd d;
  std::vector<std::string> names;
  // The smoke-limit fit: lambda at the operating point, its gradient over x, and how well the
  // affine model explains lambda on the record (R^2; NaN if lambda did not vary).
  double lambda_ss = 0;
  Eigen::Vector2d lambda_grad{0, 0};
  double lambda_r2 = 0;
};

StateLimits remap_limits(const Record& rec, const OperatingPoint& op, std::size_t k_begin,
                         std::size_t k_end, const LimitSettings& s);

}  // namespace empc::grids
