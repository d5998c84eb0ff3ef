#pragma once
// A controller table rounded as a float32 blob holds it: the reference the float32 runtime is
// compared with (the runtime tests of law leaves and of lattice leaves).
#include <vector>

#include "explicit/controller_table.hpp"

namespace empc::test {

inline expl::ControllerTable rounded_to_float(expl::ControllerTable t) {
  const auto r = [](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(m.data()[i]);
  };
  const auto rv = [](std::vector<double>& v) {
    for (double& x : v) x = static_cast<float>(x);
  };
  rv(t.speed_rpm);
  rv(t.fuel_mg);
  r(t.u_min);
  r(t.u_max);
  for (auto& g : t.nodes) {
    r(g.x_ss);
    r(g.u_ss);
    r(g.A);
    r(g.B);
    r(g.Bf);
    g.x_egr_split = static_cast<float>(g.x_egr_split);
    for (auto* set : {&g.fb, &g.ff}) {
      for (auto& c : *set) {
        r(c.theta_lb);
        r(c.theta_ub);
        for (auto& n : c.nodes) {
          r(n.a);
          n.b = static_cast<float>(n.b);
        }
        for (auto& l : c.laws) {
          r(l.K);
          r(l.k);
        }
      }
    }
  }
  return t;
}

}  // namespace empc::test
