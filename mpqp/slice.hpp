#pragma once
// 2-D slices of a partition: fix every parameter but two, cut each region with that plane and
// return the polygon (vertices in counter-clockwise order) of each region that meets it.
#include <Eigen/Dense>
#include <vector>

#include "mpqp/partition.hpp"

namespace empc::mpqp {

struct SlicePolygon {
  int region = -1;
  std::vector<double> x, y;
  double area = 0.0;
};

// `theta` gives the fixed values (its entries at ax and ay are ignored). Polygons with an area
// below min_area_fraction of the slice's box are left out.
std::vector<SlicePolygon> slice_partition(const Partition& part, const Eigen::VectorXd& theta,
                                          int ax, int ay, double min_area_fraction = 1e-12);

}  // namespace empc::mpqp
