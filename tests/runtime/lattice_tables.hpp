#pragma once
// Hand-made controller tables with lattice leaves, for the runtime's tests: a saturation
// u = clamp(K theta + k, lo, hi) as a lattice leaf next to a law leaf, a lattice leaf as a whole
// tree (its root), and a small grid around one hand-made FB controller.
#include <cstdint>

#include "explicit/controller_table.hpp"
#include "explicit/synthetic/synthetic_table.hpp"

namespace empc::test {

// Saturation bounds of the lattice leaf's output 0.
inline constexpr double kSatLo = -0.3, kSatHi = 0.3;

// A constant law: K = 0, k = (v, v).
inline expl::ExplicitLaw constant_law(int p, double v) {
  expl::ExplicitLaw l;
  l.K = Eigen::MatrixXd::Zero(2, p);
  l.k = Eigen::Vector2d(v, v);
  return l;
}

// The lattice of `saturating`: laws {0, 1, 2} = {K theta + k, lo, hi}; output 0 is
// max(lo, min(K theta + k, hi)) (masks {law 1} and {law 0, law 2}), output 1 is law 0's row 1
// alone. Three laws and three masks: both packed runs end in an unused half.
inline expl::LatticeLeaf saturation_lattice() {
  expl::LatticeLeaf l;
  l.laws = {0, 1, 2};
  l.terms = {{0b010, 0b101}, {0b001}};
  return l;
}

// `base`'s box and its root's hyperplane: left a law leaf (base's law 1), right the saturation
// lattice of base's law 0. With `root_lattice`, the whole tree is the lattice leaf.
inline expl::ExplicitController saturating(const expl::ExplicitController& base,
                                           bool root_lattice = false) {
  expl::ExplicitController c;
  c.theta_lb = base.theta_lb;
  c.theta_ub = base.theta_ub;
  const int p = base.p();
  c.laws = {base.laws[0], constant_law(p, kSatLo), constant_law(p, kSatHi),
            base.laws[base.laws.size() > 1 ? 1 : 0]};
  c.lattices = {saturation_lattice()};
  if (root_lattice) {
    c.nodes.resize(1);
    c.nodes[0].lattice = 0;
    return c;
  }
  c.nodes.resize(3);
  c.nodes[0].a = base.nodes[0].a;
  c.nodes[0].b = base.nodes[0].b;
  c.nodes[0].left = 1;
  c.nodes[0].right = 2;
  c.nodes[1].law = 3;
  c.nodes[2].lattice = 0;
  return c;
}

// A small synthetic grid whose FB and FF controllers are all `saturating` ones.
inline expl::ControllerTable saturation_table(bool root_lattice = false) {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 2;
  spec.n_fuel = 2;
  spec.depth = 1;
  spec.laws = 2;
  expl::ControllerTable t = expl::synthetic_table(spec);
  for (auto& g : t.nodes) {
    for (auto* set : {&g.fb, &g.ff}) {
      for (auto& c : *set) c = saturating(c, root_lattice);
    }
  }
  return t;
}

// A 2 x 2 synthetic grid whose node 1 FB controller (variant 0) is `fb`.
inline expl::ControllerTable table_with_fb(const expl::ExplicitController& fb) {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 2;
  spec.n_fuel = 2;
  spec.depth = 1;
  expl::ControllerTable t = expl::synthetic_table(spec);
  t.nodes[1].fb[0] = fb;
  return t;
}

}  // namespace empc::test
