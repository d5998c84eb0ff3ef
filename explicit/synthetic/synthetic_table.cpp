#include "explicit/synthetic/synthetic_table.hpp"

#include <algorithm>
#include <random>

namespace empc::expl {

namespace {

class Builder {
 public:
  explicit Builder(const SyntheticTableSpec& spec) : spec_(spec), rng_(spec.seed) {}

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }

  ExplicitController controller(const Eigen::VectorXd& lb, const Eigen::VectorXd& ub,
                                const Eigen::VectorXd& scale) {
    ExplicitController c;
    c.theta_lb = lb;
    c.theta_ub = ub;
    const int p = static_cast<int>(lb.size());
    const int n_laws = spec_.one_law ? 1 : spec_.laws;
    for (int l = 0; l < n_laws; ++l) {
      ExplicitLaw law;
      law.K.resize(2, p);
      for (int i = 0; i < 2; ++i) {
        for (int m = 0; m < p; ++m) law.K(i, m) = uniform(-0.5, 0.5) / scale[m];
      }
      law.k = Eigen::Vector2d(uniform(-1, 1), uniform(-1, 1));
      c.laws.push_back(law);
    }
    grow(c, spec_.depth, lb, ub);
    return c;
  }

 private:
  // Appends a subtree (depth-first: the node, then its left subtree, then its right) and returns
  // its index. Hyperplanes pass through a random point of the box.
  int grow(ExplicitController& c, int levels, const Eigen::VectorXd& lb,
           const Eigen::VectorXd& ub) {
    const int self = static_cast<int>(c.nodes.size());
    c.nodes.emplace_back();
    if (levels == 0) {
      if (spec_.lattice_laws > 0 && ++leaves_ % 2 == 0) {
        c.nodes[self].lattice = static_cast<int>(c.lattices.size());
        c.lattices.push_back(lattice(static_cast<int>(c.laws.size())));
      } else {
        c.nodes[self].law =
            std::uniform_int_distribution<int>(0, static_cast<int>(c.laws.size()) - 1)(rng_);
      }
      return self;
    }
    const int p = static_cast<int>(lb.size());
    Eigen::VectorXd a(p), point(p);
    double b = 0;
    int reuse = -1;
    if (self > 0 && uniform(0, 1) < spec_.reuse_hyperplane) {
      reuse = std::uniform_int_distribution<int>(0, self - 1)(rng_);
      if (c.nodes[reuse].left < 0) reuse = -1;
    }
    if (reuse >= 0) {
      a = c.nodes[reuse].a;
      b = c.nodes[reuse].b;
    } else {
      for (int m = 0; m < p; ++m) {
        a[m] = uniform(-1, 1) / (ub[m] - lb[m]);
        point[m] = uniform(lb[m], ub[m]);
      }
      b = a.dot(point);
    }
    c.nodes[self].a = a;
    c.nodes[self].b = b;
    const int left = grow(c, levels - 1, lb, ub);
    const int right = grow(c, levels - 1, lb, ub);
    c.nodes[self].left = left;
    c.nodes[self].right = right;
    return self;
  }

  // Distinct laws drawn from the controller's, and random nonzero masks over them.
  LatticeLeaf lattice(int n_laws) {
    const int n = std::min({spec_.lattice_laws, n_laws, kMaxLatticeLaws});
    std::vector<int> all(static_cast<std::size_t>(n_laws));
    for (int i = 0; i < n_laws; ++i) all[static_cast<std::size_t>(i)] = i;
    std::shuffle(all.begin(), all.end(), rng_);
    LatticeLeaf l;
    l.laws.assign(all.begin(), all.begin() + n);
    std::uniform_int_distribution<int> terms(1, std::max(1, spec_.lattice_terms));
    std::uniform_int_distribution<int> mask(1, (1 << n) - 1);
    l.terms.resize(2);
    for (auto& t : l.terms) {
      const int k = terms(rng_);
      for (int i = 0; i < k; ++i) t.push_back(static_cast<std::uint16_t>(mask(rng_)));
    }
    return l;
  }

  SyntheticTableSpec spec_;
  std::mt19937_64 rng_;
  long leaves_ = 0;
};

}  // namespace

ControllerTable synthetic_table(const SyntheticTableSpec& spec) {
  Builder rnd(spec);
  ControllerTable t;
  for (int i = 0; i < spec.n_speed; ++i) {
    t.speed_rpm.push_back(800.0 + 2000.0 * i / std::max(1, spec.n_speed - 1));
  }
  for (int j = 0; j < spec.n_fuel; ++j) {
    t.fuel_mg.push_back(5.0 + 195.0 * j / std::max(1, spec.n_fuel - 1));
  }
  t.u_min = Eigen::Vector2d(0, 0);
  t.u_max = Eigen::Vector2d(100, 100);
  // theta_fb = [dx, e, x_prev, ubar_prev]; theta_ff = [xt, rt]
  Eigen::VectorXd fb_lb(8), fb_ub(8), ff_lb(4), ff_ub(4);
  fb_lb << -0.3, -0.05, -1.5, -0.3, 0.8, 0.0, 0.0, 0.0;
  fb_ub << 0.3, 0.05, 1.5, 0.3, 3.5, 0.6, 100.0, 100.0;
  ff_lb << -1.5, -0.3, -1.5, -0.3;
  ff_ub << 1.5, 0.3, 1.5, 0.3;
  const Eigen::VectorXd fb_scale = fb_ub - fb_lb, ff_scale = (ff_ub - ff_lb) * 0.2;
  for (int i = 0; i < spec.n_speed; ++i) {
    for (int j = 0; j < spec.n_fuel; ++j) {
      const double s = spec.n_speed > 1 ? double(i) / (spec.n_speed - 1) : 0.0;
      const double f = spec.n_fuel > 1 ? double(j) / (spec.n_fuel - 1) : 0.0;
      GridNodeTables g;
      g.feasible = !(i == spec.n_speed - 1 && j == spec.n_fuel - 1);
      g.x_ss = Eigen::Vector2d(1.0 + 1.5 * f + 0.3 * s, 0.35 - 0.25 * f);
      g.u_ss = Eigen::Vector2d(60.0 - 40.0 * f + rnd.uniform(-2, 2),
                               30.0 + 40.0 * s + rnd.uniform(-2, 2));
      g.A << 0.9 + rnd.uniform(-0.05, 0.05), 0.02, 0.01, 0.85 + rnd.uniform(-0.05, 0.05);
      g.B << 0.002, -0.004, 0.001 + rnd.uniform(0, 0.001), -0.0005;
      g.Bf = Eigen::Vector2d(0.003, -0.001);
      const int variants = spec.two_variants ? 2 : 1;
      for (int v = 0; v < variants; ++v) {
        g.fb.push_back(rnd.controller(fb_lb, fb_ub, fb_scale));
        g.ff.push_back(rnd.controller(ff_lb, ff_ub, ff_scale));
      }
      g.x_egr_split = spec.two_variants ? 0.15 : 2.0;
      t.nodes.push_back(std::move(g));
    }
  }
  return t;
}

}  // namespace empc::expl
