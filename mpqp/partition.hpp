#pragma once
// The result of the offline solver: critical regions covering the feasible part of the box.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace empc::mpqp {

struct Region {
  // H-representation over theta, irredundant: theta in region  <=>  Ath theta <= bth.
  Eigen::MatrixXd Ath;
  Eigen::VectorXd bth;
  // Affine optimizer z(theta) = K theta + k.
  Eigen::MatrixXd K;
  Eigen::VectorXd k;
  // Value function V(theta) = 1/2 theta' Vq theta + vl' theta + vc.
  Eigen::MatrixXd Vq;
  Eigen::VectorXd vl;
  double vc = 0.0;
  // Active constraint indices (rows of the problem's A), ascending.
  std::vector<int> active;
  // Chebyshev ball of the region (centre, radius), computed by the solver.
  Eigen::VectorXd center;
  double radius = 0.0;
};

struct Partition {
  std::string name;
  Eigen::VectorXd theta_lb, theta_ub;  // the box the partition covers (its feasible part)
  std::vector<Region> regions;
};

}  // namespace empc::mpqp
