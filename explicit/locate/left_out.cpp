#include "explicit/locate/left_out.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "common/json_read.hpp"
#include "explicit/locate/tree_cells.hpp"

namespace empc::expl {
LeftOutRegion left_out_error(const ExplicitController& controller, const mpqp::Region& region,
                             double radius, int nu) {
  LeftOutRegion out;
  out.active = region.active;
  out.radius = radius;
  out.radius_theta = region.radius;
  out.centre = region.center;
  const std::vector<HalfSpace> rows = UnitBox(controller).rows(region.Ath, region.bth);
  for (const MetLeaf& leaf : leaves_meeting(controller, rows)) {
    ++out.leaves;
    Eigen::VectorXd at;
    const double e =
        law_error_in_cell(controller, leaf, rows, region.K.topRows(nu), region.k.head(nu), &at);
    if (at.size() > 0 && (out.worst_theta.size() == 0 || e > out.max_error)) {
      out.max_error = std::max(out.max_error, e);
      out.worst_theta = at;
    }
  }
  return out;
}

namespace {

std::vector<double> as_list(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

}  // namespace

nlohmann::json left_out_json(const LeftOutRegion& r) {
  return {{"active", r.active},
          {"radius", r.radius},
          {"radius_theta", r.radius_theta},
          {"centre", as_list(r.centre)},
          {"leaves", r.leaves},
          {"max_error", r.max_error},
          {"worst_theta", as_list(r.worst_theta)}};
}

LeftOutRegion left_out_from_json(const nlohmann::json& j, const std::string& source) {
  const JsonReader read(j, source);
  LeftOutRegion r;
  const Eigen::VectorXd active = read.vector("active");
  for (Eigen::Index i = 0; i < active.size(); ++i) {
    if (active(i) != std::floor(active(i)) || active(i) < 0)
      throw InputError(source + ": key 'active': expected row indices");
    r.active.push_back(static_cast<int>(active(i)));
  }
  r.radius = read.number("radius");
  r.radius_theta = read.number("radius_theta");
  r.centre = read.vector("centre");
  r.leaves = read.integer("leaves");
  r.max_error = read.number("max_error");
  r.worst_theta = read.vector("worst_theta");
  return r;
}

}  // namespace empc::expl
