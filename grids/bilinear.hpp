#pragma once
// Bilinear interpolation over the operating grid rho = (engine speed, fuel), clamped at the edges.
// The runtime (C) does the same arithmetic; this is the C++ side used by grids/ and tools/.
#include <array>
#include <vector>

namespace empc::grids {

// The cell of a point and the four corner weights. Corners are ordered (i,j), (i+1,j), (i,j+1),
// (i+1,j+1) with i along the first axis; weights are non-negative and sum to 1.
struct BilinearCell {
  int i = 0, j = 0;
  std::array<double, 4> w{1.0, 0.0, 0.0, 0.0};
  bool clamped = false;  // the point lay outside the grid and was moved onto its edge
};

// axis0, axis1: strictly increasing, at least 2 entries each. Throws std::invalid_argument if not.
BilinearCell bilinear_cell(const std::vector<double>& axis0, const std::vector<double>& axis1,
                           double x0, double x1);

// Interpolates a table stored row-major by (i along axis0, j along axis1): value(i, j) = v[i * n1 +
// j].
double bilinear(const std::vector<double>& axis0, const std::vector<double>& axis1,
                const std::vector<double>& values, double x0, double x1);

}  // namespace empc::grids
