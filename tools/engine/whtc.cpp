#include "tools/engine/whtc.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "tools/engine/engine_steady.hpp"
#include "tools/engine/tolerances.hpp"

namespace empc::engine {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double parse_number(const std::string& cell, const std::string& where) {
  try {
    std::size_t used = 0;
    const double v = std::stod(cell, &used);
    if (used != cell.size() || !std::isfinite(v)) throw std::invalid_argument(cell);
    return v;
  } catch (const std::exception&) {
    throw InputError(where + ": expected a finite number, got '" + cell + "'");
  }
}

}  // namespace

NormalisedCycle load_normalised_cycle(const std::filesystem::path& csv) {
  std::string text = read_file(csv);
  std::istringstream in(text);
  std::string line;
  const std::string src = csv.string();
  if (!std::getline(in, line)) throw InputError(src + ": empty file");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> head = split(line);
  const std::vector<std::string> want = {"time_s", "speed_norm_percent", "torque_norm_percent",
                                         "motoring"};
  if (head != want)
    throw InputError(src +
                     ": line 1: expected the header time_s,speed_norm_percent,"
                     "torque_norm_percent,motoring");
  NormalisedCycle c;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    const std::string at = src + ": line " + std::to_string(lineno);
    if (cells.size() != 4) throw InputError(at + ": expected 4 columns");
    const double t = parse_number(cells[0], at + ", column time_s");
    const double n = parse_number(cells[1], at + ", column speed_norm_percent");
    const double m = parse_number(cells[3], at + ", column motoring");
    if (m != 0 && m != 1) throw InputError(at + ", column motoring: expected 0 or 1");
    const double q = m == 1 ? 0.0 : parse_number(cells[2], at + ", column torque_norm_percent");
    if (!c.time_s.empty() && !(t > c.time_s.back()))
      throw InputError(at + ", column time_s: expected increasing times");
    if (n < -5 || n > 150) throw InputError(at + ", column speed_norm_percent: expected -5..150");
    if (q < -100 || q > 100)
      throw InputError(at + ", column torque_norm_percent: expected -100..100");
    c.time_s.push_back(t);
    c.speed_pct.push_back(n);
    c.torque_pct.push_back(q);
    c.motoring.push_back(m == 1 ? 1 : 0);
  }
  if (c.time_s.size() < 2) throw InputError(src + ": expected at least two rows");
  return c;
}

TorqueMap::TorqueMap(const EngineParameters& p, const FullLoadCurve& curve, double fuel_step)
    : curve_(curve) {
  for (const auto& pt : curve.points()) speeds_.push_back(pt.n_rpm);
  for (double f = 0; f < p.ranges.u_delta_max - kRoundoffSlack; f += fuel_step) fuels_.push_back(f);
  fuels_.push_back(p.ranges.u_delta_max);
  M_.assign(speeds_.size() * fuels_.size(), 0);
  const EngineSteadyState steady(p);
  for (std::size_t i = 0; i < speeds_.size(); ++i) {
    const double n = speeds_[i];
    // Warm start along the fuel axis; each column starts from the full-load equilibrium region.
    std::optional<State> warm;
    for (std::size_t j = 0; j < fuels_.size(); ++j) {
      const grids::PlantInputs u{n, fuels_[j], curve_.u_egr_at(n), curve_.u_vgt_at(n)};
      SteadyResult r = steady.solve(u, warm);
      if (!r.converged) {
        r = steady.solve(u);
        if (!r.converged) ++unconverged_;
      }
      if (r.converged) warm = r.x;
      M_[i * fuels_.size() + j] = r.s.M_e;
    }
  }
}

void TorqueMap::column(double n, std::vector<double>& out) const {
  const std::size_t nf = fuels_.size();
  out.resize(nf);
  std::size_t i = 0;
  double w = 0;
  if (n <= speeds_.front()) {
    i = 0;
  } else if (n >= speeds_.back()) {
    i = speeds_.size() - 2;
    w = 1;
  } else {
    i = static_cast<std::size_t>(std::upper_bound(speeds_.begin(), speeds_.end(), n) -
                                 speeds_.begin()) -
        1;
    w = (n - speeds_[i]) / (speeds_[i + 1] - speeds_[i]);
  }
  for (std::size_t j = 0; j < nf; ++j) out[j] = (1 - w) * M_[i * nf + j] + w * M_[(i + 1) * nf + j];
}

double TorqueMap::torque(double n, double f) const {
  std::vector<double> col;
  column(n, col);
  f = std::clamp(f, fuels_.front(), fuels_.back());
  const std::size_t j = std::min<std::size_t>(
      static_cast<std::size_t>(std::upper_bound(fuels_.begin(), fuels_.end(), f) - fuels_.begin()),
      fuels_.size() - 1);
  const std::size_t a = j - 1;
  const double w = (f - fuels_[a]) / (fuels_[j] - fuels_[a]);
  return (1 - w) * col[a] + w * col[j];
}

double TorqueMap::fuel_for(double n, double T) const {
  std::vector<double> col;
  column(n, col);
  const double f_max = curve_.u_delta_at(n);
  if (T <= col.front()) return 0;
  for (std::size_t j = 1; j < fuels_.size(); ++j)
    if (col[j] >= T) {
      const double f =
          fuels_[j - 1] + (T - col[j - 1]) / (col[j] - col[j - 1]) * (fuels_[j] - fuels_[j - 1]);
      return std::min(f, f_max);
    }
  return f_max;
}

DriveCycle denormalise(const NormalisedCycle& c, const FullLoadCurve& curve, const Gtr4Speeds& g,
                       const TorqueMap& map, double dt) {
  DriveCycle out;
  out.dt_s = dt;
  out.speeds = g;
  const double t0 = c.time_s.front();
  const double span = c.time_s.back() - t0 + 1;  // the last row lasts one second
  const long n = std::lround(span / dt);
  const double speed_factor = (0.45 * g.n_lo + 0.45 * g.n_pref + 0.1 * g.n_hi - g.n_idle) * 2.0327;
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double tc = t0 + t;
    // Rows a (at or before tc) and b (after it).
    std::size_t b = static_cast<std::size_t>(
        std::upper_bound(c.time_s.begin(), c.time_s.end(), tc) - c.time_s.begin());
    std::size_t a = b == 0 ? 0 : b - 1;
    if (b >= c.time_s.size()) b = a;
    const double w = b == a ? 0 : (tc - c.time_s[a]) / (c.time_s[b] - c.time_s[a]);
    const std::size_t nearest = w < 0.5 ? a : b;
    const bool motoring = c.motoring[nearest] != 0;
    const double sp = (1 - w) * c.speed_pct[a] + w * c.speed_pct[b];
    double tq;
    if (c.motoring[a] && !c.motoring[b])
      tq = c.torque_pct[b];
    else if (c.motoring[b] && !c.motoring[a])
      tq = c.torque_pct[a];
    else
      tq = (1 - w) * c.torque_pct[a] + w * c.torque_pct[b];
    const double ne = std::clamp(sp / 100 * speed_factor + g.n_idle, curve.n_min(), curve.n_max());
    double torque, fuel;
    if (motoring) {
      fuel = 0;
      torque = map.motoring_torque(ne);
    } else {
      torque = tq / 100 * curve.torque_at(ne);
      fuel = map.fuel_for(ne, torque);
    }
    out.t_s.push_back(t);
    out.n_e_rpm.push_back(ne);
    out.torque_Nm.push_back(torque);
    out.u_delta_mg.push_back(fuel);
    out.u_egr_pct.push_back(map.u_egr(ne));
    out.u_vgt_pct.push_back(map.u_vgt(ne));
    out.motoring.push_back(motoring ? 1 : 0);
  }
  return out;
}

DriveCycle make_whtc(const EngineParameters& p, const std::filesystem::path& cycle_csv,
                     double n_idle, double dt) {
  const NormalisedCycle c =
      load_normalised_cycle(cycle_csv.empty() ? default_whtc_path() : cycle_csv);
  FullLoadOptions fo;
  fo.n_min = p.ranges.n_e_min;
  fo.n_max = p.ranges.n_e_max;
  const FullLoadCurve curve = compute_full_load(p, fo);
  const Gtr4Speeds g = gtr4_speeds(curve, n_idle);
  const TorqueMap map(p, curve);
  return denormalise(c, curve, g, map, dt);
}

std::string drive_cycle_csv(const DriveCycle& c) {
  std::string out = "t_s,n_e_rpm,torque_Nm,u_delta_mg\n";
  char buf[160];
  for (std::size_t k = 0; k < c.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.2f,%.6g,%.6g,%.6g\n", c.t_s[k], c.n_e_rpm[k], c.torque_Nm[k],
                  c.u_delta_mg[k]);
    out += buf;
  }
  return out;
}

}  // namespace empc::engine
