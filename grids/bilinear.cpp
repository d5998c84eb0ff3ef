#include "grids/bilinear.hpp"

#include <algorithm>
#include <stdexcept>

namespace empc::grids {

namespace {

void check_axis(const std::vector<double>& axis, const char* name) {
  if (axis.size() < 2) throw std::invalid_argument(std::string(name) + ": needs at least 2 nodes");
  for (std::size_t k = 1; k < axis.size(); ++k)
    if (!(axis[k] > axis[k - 1]))
      throw std::invalid_argument(std::string(name) + ": nodes must be strictly increasing");
}

// Index of the cell [axis[i], axis[i+1]] holding x (after clamping) and the fraction along it.
int locate(const std::vector<double>& axis, double& x, bool& clamped, double& t) {
  if (!(x >= axis.front())) {  // also catches NaN: clamp to the first node
    x = axis.front();
    clamped = true;
  } else if (x > axis.back()) {
    x = axis.back();
    clamped = true;
  }
  const auto it = std::upper_bound(axis.begin(), axis.end(), x);
  int i = static_cast<int>(it - axis.begin()) - 1;
  i = std::clamp(i, 0, static_cast<int>(axis.size()) - 2);
  t = (x - axis[i]) / (axis[i + 1] - axis[i]);
  return i;
}

}  // namespace

BilinearCell bilinear_cell(const std::vector<double>& axis0, const std::vector<double>& axis1,
                           double x0, double x1) {
  check_axis(axis0, "axis0");
  check_axis(axis1, "axis1");
  BilinearCell c;
  double t0 = 0, t1 = 0;
  c.i = locate(axis0, x0, c.clamped, t0);
  c.j = locate(axis1, x1, c.clamped, t1);
  c.w = {(1 - t0) * (1 - t1), t0 * (1 - t1), (1 - t0) * t1, t0 * t1};
  return c;
}

double bilinear(const std::vector<double>& axis0, const std::vector<double>& axis1,
                const std::vector<double>& values, double x0, double x1) {
  const std::size_t n1 = axis1.size();
  if (values.size() != axis0.size() * n1)
    throw std::invalid_argument("bilinear: table size does not match the axes");
  const BilinearCell c = bilinear_cell(axis0, axis1, x0, x1);
  const auto v = [&](int i, int j) { return values[static_cast<std::size_t>(i) * n1 + j]; };
  return c.w[0] * v(c.i, c.j) + c.w[1] * v(c.i + 1, c.j) + c.w[2] * v(c.i, c.j + 1) +
         c.w[3] * v(c.i + 1, c.j + 1);
}

}  // namespace empc::grids
