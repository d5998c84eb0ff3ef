#include "grids/tuning_regions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/json_read.hpp"
#include "grids/tolerances.hpp"

namespace empc::grids {

namespace {

bool contains(const TuningRegion& r, double n, double q, double x) {
  return n >= r.n_e_lo && n < r.n_e_hi && q >= r.fuel_lo && q < r.fuel_hi && x >= r.x_egr_lo &&
         x < r.x_egr_hi;
}

bool same_column(const TuningRegion& r, double n, double q) {
  return n >= r.n_e_lo && n < r.n_e_hi && q >= r.fuel_lo && q < r.fuel_hi;
}

struct Span {
  double n_lo, n_hi, q_lo, q_hi, x_lo, x_hi;
};

Span span_of(const TuningConfig& c) {
  Span s{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const auto& r : c.regions) {
    s.n_lo = std::min(s.n_lo, r.n_e_lo);
    s.n_hi = std::max(s.n_hi, r.n_e_hi);
    s.q_lo = std::min(s.q_lo, r.fuel_lo);
    s.q_hi = std::max(s.q_hi, r.fuel_hi);
    s.x_lo = std::min(s.x_lo, r.x_egr_lo);
    s.x_hi = std::max(s.x_hi, r.x_egr_hi);
  }
  return s;
}

// Clamps into [lo, hi): the upper edge itself belongs to no half-open box.
double clamp_half_open(double v, double lo, double hi) {
  if (!(v >= lo)) return lo;
  if (v >= hi) return std::nextafter(hi, lo);
  return v;
}

std::pair<double, double> read_range(const JsonReader& r, const std::string& key) {
  const Eigen::VectorXd v = r.vector(key, 2);
  if (!(v(1) > v(0))) r.fail(key, "[lo, hi] with lo < hi");
  return {v(0), v(1)};
}

Eigen::Matrix2d read_weight(const JsonReader& r, const std::string& key, bool definite) {
  const Eigen::Matrix2d m = r.matrix(key, 2, 2);
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > tol::kSameWeights * (1 + m.cwiseAbs().maxCoeff()))
    r.fail(key, "a symmetric 2 x 2 matrix");
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(m).eigenvalues();
  if (definite ? !(ev.minCoeff() > 0) : !(ev.minCoeff() >= 0))
    r.fail(key, definite ? "a positive definite matrix" : "a positive semidefinite matrix");
  return m;
}

}  // namespace

TuningWeights read_tuning_weights(const JsonReader& r) {
  TuningWeights w;
  w.Q_e = read_weight(r, "Q_e", false);
  w.R = read_weight(r, "R", true);
  w.Q_ff = read_weight(r, "Q_ff", false);
  w.R_ff = read_weight(r, "R_ff", true);
  return w;
}

TuningConfig read_tuning_config(const JsonReader& reader) {
  TuningConfig c;
  c.boundary_band = reader.number_in("boundary_band", 0.0, 0.5);
  const auto regions = reader.array_of_objects("regions");
  if (regions.size() != 7)
    reader.fail("regions", "seven tuning regions (paper, Sec. III-A)",
                std::to_string(regions.size()));
  for (const auto& r : regions) {
    TuningRegion t;
    t.name = r.string("name");
    std::tie(t.n_e_lo, t.n_e_hi) = read_range(r, "n_e_rpm");
    std::tie(t.fuel_lo, t.fuel_hi) = read_range(r, "fuel_mg");
    std::tie(t.x_egr_lo, t.x_egr_hi) = read_range(r, "x_egr");
    t.weights = read_tuning_weights(r);
    c.regions.push_back(std::move(t));
  }
  // The regions must tile their span: sample cell centres of a fine lattice.
  const Span s = span_of(c);
  constexpr int kSamples = 24;
  for (int a = 0; a < kSamples; ++a)
    for (int b = 0; b < kSamples; ++b)
      for (int e = 0; e < kSamples; ++e) {
        const double n = s.n_lo + (a + 0.5) / kSamples * (s.n_hi - s.n_lo);
        const double q = s.q_lo + (b + 0.5) / kSamples * (s.q_hi - s.q_lo);
        const double x = s.x_lo + (e + 0.5) / kSamples * (s.x_hi - s.x_lo);
        int hits = 0;
        for (const auto& r : c.regions) hits += contains(r, n, q, x) ? 1 : 0;
        if (hits != 1)
          reader.fail("regions", "boxes that tile their span without gaps or overlaps",
                      std::to_string(hits) + " regions contain (n_e " + std::to_string(n) +
                          " rpm, fuel " + std::to_string(q) + " mg, x_egr " + std::to_string(x) +
                          ")");
      }
  return c;
}

int region_of(const TuningConfig& config, double n_e_rpm, double fuel_mg, double x_egr) {
  const Span s = span_of(config);
  const double n = clamp_half_open(n_e_rpm, s.n_lo, s.n_hi);
  const double q = clamp_half_open(fuel_mg, s.q_lo, s.q_hi);
  const double x = clamp_half_open(x_egr, s.x_lo, s.x_hi);
  for (std::size_t k = 0; k < config.regions.size(); ++k)
    if (contains(config.regions[k], n, q, x)) return static_cast<int>(k);
  return -1;  // only if the config was not validated by read_tuning_config
}

std::vector<TuningVariant> tuning_variants(const TuningConfig& config, double n_e_rpm,
                                           double fuel_mg, double x_egr) {
  std::vector<TuningVariant> out;
  const int home = region_of(config, n_e_rpm, fuel_mg, x_egr);
  if (home < 0) return out;
  const Span s = span_of(config);
  const double n = clamp_half_open(n_e_rpm, s.n_lo, s.n_hi);
  const double q = clamp_half_open(fuel_mg, s.q_lo, s.q_hi);
  const auto variant = [&](int k) {
    const auto& r = config.regions[static_cast<std::size_t>(k)];
    return TuningVariant{k, r.x_egr_lo, r.x_egr_hi};
  };
  out.push_back(variant(home));
  for (std::size_t k = 0; k < config.regions.size(); ++k) {
    const auto& r = config.regions[k];
    if (static_cast<int>(k) == home || !same_column(r, n, q)) continue;
    // Distance from x_egr to the region's x_egr interval.
    const double dist = std::max({0.0, r.x_egr_lo - x_egr, x_egr - r.x_egr_hi});
    if (dist <= config.boundary_band) out.push_back(variant(static_cast<int>(k)));
  }
  return out;
}

}  // namespace empc::grids
