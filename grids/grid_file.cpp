#include <cmath>
#include <limits>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"
#include "grids/grid.hpp"
#include "grids/identification.hpp"
#include "grids/tolerances.hpp"

namespace empc::grids {

namespace {

nlohmann::json nullable(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

double read_nullable(const JsonReader& r, const std::string& key) {
  if (!r.has(key)) r.fail(key, "a number or null", "nothing (the key is missing)");
  if (r.doc().at(key).is_null()) return std::numeric_limits<double>::quiet_NaN();
  return r.number(key);
}

nlohmann::json weights_json(const TuningWeights& w) {
  return {{"Q_e", to_json(w.Q_e)},
          {"R", to_json(w.R)},
          {"Q_ff", to_json(w.Q_ff)},
          {"R_ff", to_json(w.R_ff)}};
}

nlohmann::json region_json(const TuningRegion& r) {
  nlohmann::json j = weights_json(r.weights);
  j["name"] = r.name;
  j["n_e_rpm"] = {r.n_e_lo, r.n_e_hi};
  j["fuel_mg"] = {r.fuel_lo, r.fuel_hi};
  j["x_egr"] = {r.x_egr_lo, r.x_egr_hi};
  return j;
}

std::string point_name(const GridPoint& p) {
  std::ostringstream s;
  s << "point (" << p.i << ", " << p.j << ") at " << p.n_e_rpm << " rpm, " << p.fuel_mg << " mg";
  return s.str();
}

nlohmann::json point_json(const GridPoint& p, const Grid& g) {
  nlohmann::json tuning = nlohmann::json::array();
  for (const auto& v : p.tuning) {
    const auto& reg = g.regions.at(static_cast<std::size_t>(v.region));
    nlohmann::json t = weights_json(reg.weights);
    t["region"] = v.region;
    t["name"] = reg.name;
    t["x_egr"] = {v.x_egr_lo, v.x_egr_hi};
    tuning.push_back(std::move(t));
  }
  return {{"i", p.i},
          {"j", p.j},
          {"n_e_rpm", p.n_e_rpm},
          {"fuel_mg", p.fuel_mg},
          {"feasible", p.feasible},
          {"carried_from", p.carried_from >= 0 ? nlohmann::json(p.carried_from) : nullptr},
          {"note", p.note},
          {"calibration_note", p.calibration_note},
          {"A", to_json(p.A)},
          {"B", to_json(p.B)},
          {"B_f", to_json_vector(p.B_f)},
          {"x_ss", to_json_vector(p.x_ss)},
          {"u_ss", to_json_vector(p.u_ss)},
          {"w_ss", p.w_ss},
          {"r", to_json_vector(p.r)},
          {"C", to_json(p.C)},
          {"d", to_json_vector(p.d)},
          {"u_min", to_json_vector(p.u_min)},
          {"u_max", to_json_vector(p.u_max)},
          {"lambda_ss", p.lambda_ss},
          {"p_em_ss_bar", p.p_em_ss_bar},
          {"omega_t_ss_rad_s", p.omega_t_ss_rad_s},
          {"lambda_grad", to_json_vector(p.lambda_grad)},
          {"lambda_r2", nullable(p.lambda_r2)},
          {"fit_onestep_p_im", nullable(p.fit_onestep_p_im)},
          {"fit_onestep_x_egr", nullable(p.fit_onestep_x_egr)},
          {"fit_free_p_im", nullable(p.fit_free_p_im)},
          {"fit_free_x_egr", nullable(p.fit_free_x_egr)},
          {"fit_free_ls_p_im", nullable(p.fit_free_ls_p_im)},
          {"fit_free_ls_x_egr", nullable(p.fit_free_ls_x_egr)},
          {"spectral_radius", p.spectral_radius},
          {"rank", p.rank},
          {"tuning", tuning},
          {"warnings", p.warnings}};
}

std::vector<double> axis(const JsonReader& r, const std::string& key, int size) {
  const Eigen::VectorXd v = r.vector(key, size);
  for (Eigen::Index k = 1; k < v.size(); ++k)
    if (!(v(k) > v(k - 1))) r.fail(key, "strictly increasing values");
  return {v.data(), v.data() + v.size()};
}

// The point's place on the grid and whether it is feasible or carries another point's values.
void read_point_place(const JsonReader& r, const Grid& g, int index, GridPoint& p) {
  p.i = r.integer("i");
  p.j = r.integer("j");
  if (p.i != index / kFuels || p.j != index % kFuels)
    r.fail("i",
           "indices (" + std::to_string(index / kFuels) + ", " + std::to_string(index % kFuels) +
               ") for entry " + std::to_string(index) + " (row-major, speed first)",
           "(" + std::to_string(p.i) + ", " + std::to_string(p.j) + ")");
  p.n_e_rpm = r.number("n_e_rpm");
  p.fuel_mg = r.number("fuel_mg");
  if (std::abs(p.n_e_rpm - g.n_e_rpm[static_cast<std::size_t>(p.i)]) >
      tol::kRoundoffSlack * p.n_e_rpm)
    r.fail("n_e_rpm",
           "the speed axis value " + std::to_string(g.n_e_rpm[static_cast<std::size_t>(p.i)]));
  if (std::abs(p.fuel_mg - g.fuel_mg[static_cast<std::size_t>(p.j)]) >
      tol::kRoundoffSlack * p.fuel_mg)
    r.fail("fuel_mg",
           "the fuel axis value " + std::to_string(g.fuel_mg[static_cast<std::size_t>(p.j)]));
  p.feasible = r.boolean("feasible");
  if (!r.has("carried_from")) r.fail("carried_from", "an index or null", "nothing");
  if (!r.doc().at("carried_from").is_null()) {
    p.carried_from = r.integer("carried_from");
    if (p.carried_from < 0 || p.carried_from >= kPoints)
      r.fail("carried_from", "a point index in [0, 99)", std::to_string(p.carried_from));
  }
  if (!p.feasible && p.carried_from < 0)
    r.fail("carried_from", "the index of the feasible point an infeasible point copies", "null");
}

// The LPV model, operating point, limits, calibration outcome and fits.
void read_point_model(const JsonReader& r, const Grid& g, GridPoint& p) {
  p.A = r.matrix("A", 2, 2);
  p.B = r.matrix("B", 2, 2);
  p.B_f = r.vector("B_f", 2);
  p.x_ss = r.vector("x_ss", 2);
  p.u_ss = r.vector("u_ss", 2);
  p.w_ss = r.number("w_ss");
  p.r = r.vector("r", 2);
  const int m = static_cast<int>(g.limit_names.size());
  p.C = r.matrix("C", m, 2);
  p.d = r.vector("d", m);
  p.u_min = r.vector("u_min", 2);
  p.u_max = r.vector("u_max", 2);
  if (!(p.u_max.array() > p.u_min.array()).all()) r.fail("u_max", "u_max > u_min");
  p.lambda_ss = r.number("lambda_ss");
  p.p_em_ss_bar = r.number("p_em_ss_bar");
  p.omega_t_ss_rad_s = r.number("omega_t_ss_rad_s");
  p.lambda_grad = r.vector("lambda_grad", 2);
  p.lambda_r2 = read_nullable(r, "lambda_r2");
  p.fit_onestep_p_im = read_nullable(r, "fit_onestep_p_im");
  p.fit_onestep_x_egr = read_nullable(r, "fit_onestep_x_egr");
  p.fit_free_p_im = read_nullable(r, "fit_free_p_im");
  p.fit_free_x_egr = read_nullable(r, "fit_free_x_egr");
  p.fit_free_ls_p_im = read_nullable(r, "fit_free_ls_p_im");
  p.fit_free_ls_x_egr = read_nullable(r, "fit_free_ls_x_egr");
  p.spectral_radius = r.number("spectral_radius");
  p.rank = r.integer("rank");
}

// One tuning variant of a point: its region, x_egr interval and the region's weights inline.
TuningVariant read_tuning_variant(const JsonReader& t, const Grid& g) {
  TuningVariant v;
  v.region = t.integer("region");
  if (v.region < 0 || v.region >= static_cast<int>(g.regions.size()))
    t.fail("region", "a region index in [0, " + std::to_string(g.regions.size()) + ")",
           std::to_string(v.region));
  const Eigen::VectorXd x = t.vector("x_egr", 2);
  v.x_egr_lo = x(0);
  v.x_egr_hi = x(1);
  // The inline weights are for readers without this loader; they must match the region.
  const auto& w = g.regions[static_cast<std::size_t>(v.region)].weights;
  const std::pair<const char*, const Eigen::Matrix2d*> mats[] = {
      {"Q_e", &w.Q_e}, {"R", &w.R}, {"Q_ff", &w.Q_ff}, {"R_ff", &w.R_ff}};
  for (const auto& [key, ref] : mats)
    if (!t.matrix(key, 2, 2).isApprox(*ref, tol::kSameWeights))
      t.fail(key, "the weights of region " + std::to_string(v.region));
  return v;
}

GridPoint read_point(const JsonReader& r, const Grid& g, int index) {
  GridPoint p;
  read_point_place(r, g, index, p);
  p.note = r.string("note");
  p.calibration_note = r.string("calibration_note");
  read_point_model(r, g, p);
  const auto tuning = r.array_of_objects("tuning");
  if (tuning.empty()) r.fail("tuning", "at least one tuning variant");
  for (const auto& t : tuning) p.tuning.push_back(read_tuning_variant(t, g));
  if (!r.has("warnings") || !r.doc().at("warnings").is_array())
    r.fail("warnings", "a list of strings");
  for (const auto& w : r.doc().at("warnings")) {
    if (!w.is_string()) r.fail("warnings", "a list of strings");
    p.warnings.push_back(w.get<std::string>());
  }
  return p;
}

}  // namespace

nlohmann::json grid_to_json(const Grid& g) {
  nlohmann::json regions = nlohmann::json::array();
  for (const auto& r : g.regions) regions.push_back(region_json(r));
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : g.points) points.push_back(point_json(p, g));
  return {{"format", "empc-grid"},
          {"version", g.version},
          {"units",
           {{"x", {"bar", "fraction"}},
            {"u", {"%", "%"}},
            {"w", "mg/cycle/cylinder"},
            {"n_e", "rpm"},
            {"fuel", "mg/cycle/cylinder"},
            {"C_rows", "smoke_lambda: lambda units; p_im_max: bar"},
            {"lambda", "1"},
            {"p_em", "bar"},
            {"omega_t", "rad/s"},
            {"fit", "percent"},
            {"sample_time", "s"}}},
          {"state_names", {"p_im", "x_egr"}},
          {"input_names", {"u_egr", "u_vgt"}},
          {"sample_time_s", g.dt_s},
          {"n_e_rpm", g.n_e_rpm},
          {"fuel_mg", g.fuel_mg},
          {"full_load_fuel_mg", g.full_load_fuel_mg},
          {"limit_names", g.limit_names},
          {"tuning", {{"boundary_band", g.boundary_band}, {"regions", regions}}},
          {"calibration_margin_pct", to_json_vector(g.margin_pct)},
          {"points", points},
          {"provenance", g.provenance}};
}

void save_grid(const Grid& grid, const std::filesystem::path& path) {
  write_file_atomic(path, grid_to_json(grid).dump(1) + "\n");
}

Grid grid_from_json(const nlohmann::json& doc, const std::string& source) {
  const JsonReader r(doc, source);
  Grid g;
  if (r.string("format") != "empc-grid") r.fail("format", "\"empc-grid\"", r.string("format"));
  g.version = r.integer("version");
  if (g.version != kGridFileVersion)
    r.fail("version", std::to_string(kGridFileVersion), std::to_string(g.version));
  r.object("units");  // must be present; its content is documentation
  g.dt_s = r.number_in("sample_time_s", 1e-4, 1.0);
  g.n_e_rpm = axis(r, "n_e_rpm", kSpeeds);
  g.fuel_mg = axis(r, "fuel_mg", kFuels);
  const Eigen::VectorXd fl = r.vector("full_load_fuel_mg", kSpeeds);
  g.full_load_fuel_mg.assign(fl.data(), fl.data() + fl.size());
  if (!r.has("limit_names")) r.fail("limit_names", "a non-empty list of strings", "nothing");
  const auto& names = doc.at("limit_names");
  if (!names.is_array() || names.empty()) r.fail("limit_names", "a non-empty list of strings");
  for (const auto& n : names) {
    if (!n.is_string()) r.fail("limit_names", "a list of strings");
    g.limit_names.push_back(n.get<std::string>());
  }
  g.margin_pct = r.vector("calibration_margin_pct", 2);
  if (!(g.margin_pct.array() >= 0).all())
    r.fail("calibration_margin_pct", "non-negative margins (%)");
  const TuningConfig tc = read_tuning_config(r.object("tuning"));
  g.regions = tc.regions;
  g.boundary_band = tc.boundary_band;
  const auto pts = r.array_of_objects("points");
  if (static_cast<int>(pts.size()) != kPoints)
    r.fail("points", std::to_string(kPoints) + " points (9 speeds x 11 fuel values)",
           std::to_string(pts.size()));
  for (int k = 0; k < kPoints; ++k)
    g.points.push_back(read_point(pts[static_cast<std::size_t>(k)], g, k));
  int feasible = 0;
  for (auto& p : g.points) {
    feasible += p.feasible ? 1 : 0;
    if (!p.feasible && !g.points[static_cast<std::size_t>(p.carried_from)].feasible)
      r.fail("points[" + std::to_string(p.i * kFuels + p.j) + "].carried_from",
             "the index of a feasible point");
    const double rho = spectral_radius(p.A);
    if (!(rho < 1.0)) {
      const std::string w = point_name(p) + ": identified A is not stable (spectral radius " +
                            std::to_string(rho) + ")";
      g.warnings.push_back(w);
    }
    if ((p.u_ss.array() < p.u_min.array() - tol::kRoundoffSlack).any() ||
        (p.u_ss.array() > p.u_max.array() + tol::kRoundoffSlack).any())
      g.warnings.push_back(point_name(p) + ": u_ss lies outside [u_min, u_max]");
  }
  if (feasible == 0) r.fail("points", "at least one feasible point");
  if (r.has("provenance")) g.provenance = doc.at("provenance");
  return g;
}

Grid load_grid(const std::filesystem::path& path) {
  const JsonReader r = JsonReader::from_file(path);
  return grid_from_json(r.doc(), path.string());
}

}  // namespace empc::grids
