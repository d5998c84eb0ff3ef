#include "tools/engine/engine_parameters.hpp"

#include <cstdlib>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"

namespace empc::engine {

namespace fs = std::filesystem;

namespace {

double positive(const JsonReader& r, const std::string& key) {
  const double v = r.number(key);
  if (!(v > 0)) r.fail(key, "a positive finite number", std::to_string(v));
  return v;
}

template <std::size_t N>
std::array<double, N> fixed_vector(const JsonReader& r, const std::string& key) {
  const Eigen::VectorXd v = r.vector(key, static_cast<int>(N));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = v(static_cast<Eigen::Index>(i));
  return out;
}

void read_range(const JsonReader& r, const std::string& key, double& lo, double& hi) {
  const Eigen::VectorXd v = r.vector(key, 2);
  if (!(v(0) < v(1))) r.fail(key, "[min, max] with min < max");
  lo = v(0);
  hi = v(1);
}

// Finds a shipped data file: below the source tree, or beside the executable's folder.
fs::path locate(const std::string& relative, const char* env) {
  if (const char* e = std::getenv(env); e && *e) return fs::path(e);
  std::vector<fs::path> candidates;
#ifdef EMPC_SOURCE_DIR
  candidates.push_back(fs::path(EMPC_SOURCE_DIR) / relative);
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / relative);
    candidates.push_back(exe.parent_path().parent_path() / relative);
    candidates.push_back(exe.parent_path().parent_path() / "share" / "empc" / relative);
  }
  for (const auto& c : candidates)
    if (fs::exists(c, ec)) return c;
  std::string tried;
  for (const auto& c : candidates) tried += "\n  " + c.string();
  throw InputError("cannot find the shipped file " + relative + " (set " + env +
                   " or pass the file explicitly); tried:" + tried);
}

}  // namespace

fs::path default_engine_parameter_path() {
  return locate("data/engine/wahlstrom_eriksson_2011.json", "EMPC_ENGINE_FILE");
}

fs::path default_whtc_path() {
  return locate("data/cycles/whtc.csv", "EMPC_WHTC_FILE");
}

namespace {

// A number too large for a double ("1e999", the only way JSON spells a non-finite value) makes
// nlohmann throw out_of_range without saying where; find the literal and name its key.
[[noreturn]] void number_overflow(const std::string& source, const std::string& text,
                                  const std::string& message) {
  const auto q1 = message.find('\''), q2 = message.rfind('\'');
  std::string key = "?";
  if (q1 != std::string::npos && q2 > q1) {
    const std::string literal = message.substr(q1 + 1, q2 - q1 - 1);
    const auto at = text.find(literal);
    const auto colon = at == std::string::npos ? std::string::npos : text.rfind(':', at);
    const auto close = colon == std::string::npos ? std::string::npos : text.rfind('"', colon);
    const auto open =
        close == std::string::npos || close == 0 ? std::string::npos : text.rfind('"', close - 1);
    if (open != std::string::npos) key = text.substr(open + 1, close - open - 1);
  }
  throw InputError(source + ": key '" + key + "': expected a finite number, got " + message);
}

JsonReader read_document(const fs::path& path) {
  const std::string text = read_file(path);
  try {
    return JsonReader(nlohmann::json::parse(text), path.string());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path.string() + ": not valid JSON (byte " + std::to_string(e.byte) +
                     "): " + e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    number_overflow(path.string(), text, e.what());
  }
}

}  // namespace

namespace {

// PI_egropt must lie inside (0, 1) by at least this: the EGR valve's flow divides by
// 1 - PI_egropt (engine_model.cpp), and a ratio at 0 or 1 is no optimum.
constexpr double kPiEgrOptMargin = 1e-6;

// input_ranges: the speed, fuel and actuator ranges the model is valid on.
void read_input_ranges(const JsonReader& doc, EngineParameters& p) {
  const JsonReader ranges = doc.object("input_ranges");
  read_range(ranges, "n_e_rpm", p.ranges.n_e_min, p.ranges.n_e_max);
  double fuel_lo = 0;
  read_range(ranges, "u_delta_mg_per_cycle_per_cyl", fuel_lo, p.ranges.u_delta_max);
  read_range(ranges, "u_egr_percent_open", p.ranges.u_egr_min, p.ranges.u_egr_max);
  read_range(ranges, "u_vgt_percent_open", p.ranges.u_vgt_min, p.ranges.u_vgt_max);
  if (p.ranges.n_e_min <= 0) ranges.fail("n_e_rpm", "a positive minimum speed");
}

// gas, ambient and manifolds.
void read_gas_and_manifolds(const JsonReader& par, EngineParameters& p) {
  const JsonReader gas = par.object("gas");
  p.c_pa = positive(gas, "c_pa");
  p.c_pe = positive(gas, "c_pe");
  p.R_a = positive(gas, "R_a");
  p.R_e = positive(gas, "R_e");
  p.c_va = positive(gas, "c_va");
  p.c_ve = positive(gas, "c_ve");
  p.gamma_a = positive(gas, "gamma_a");
  p.gamma_e = positive(gas, "gamma_e");
  p.gamma_c = positive(gas, "gamma_c");

  const JsonReader amb = par.object("ambient");
  p.T_amb = positive(amb, "T_amb");
  p.p_amb = positive(amb, "p_amb");
  p.T_w = positive(amb, "T_w");

  const JsonReader man = par.object("manifolds");
  p.V_im = positive(man, "V_im");
  p.V_em = positive(man, "V_em");
  p.T_im = positive(man, "T_im");
  p.p_im_init = positive(man, "p_im_Init");
  p.p_em_init = positive(man, "p_em_Init");
}

// cylinder and exhaust_pipe.
void read_cylinder(const JsonReader& par, EngineParameters& p) {
  const JsonReader cyl = par.object("cylinder");
  p.V_d = positive(cyl, "V_d");
  p.r_c = positive(cyl, "r_c");
  p.n_cyl = positive(cyl, "n_cyl");
  p.q_HV = positive(cyl, "q_HV");
  p.AFs = positive(cyl, "AFs");
  p.X_Oc = positive(cyl, "X_Oc");
  p.c_vol = fixed_vector<3>(cyl, "c_volVec");
  p.eta_igch = positive(cyl, "eta_igch");
  p.c_fric = fixed_vector<3>(cyl, "c_fricVec");
  p.eta_sc = positive(cyl, "eta_sc");
  p.x_cv = cyl.number("x_cv");
  p.T_1_init = positive(cyl, "T_1_Init");
  p.x_r_init = cyl.number_in("x_r_Init", 0, 1);

  const JsonReader pipe = par.object("exhaust_pipe");
  p.h_tot = positive(pipe, "h_tot");
  p.d_pipe = positive(pipe, "d_pipe");
  p.l_pipe = positive(pipe, "l_pipe");
  p.n_pipe = positive(pipe, "n_pipe");
}

// egr: the valve's area, flow parabola and actuator.
void read_egr(const JsonReader& par, EngineParameters& p) {
  const JsonReader egr = par.object("egr");
  p.A_egrmax = positive(egr, "A_egrmax");
  p.Pi_egropt = egr.number_in("PI_egropt", kPiEgrOptMargin, 1 - kPiEgrOptMargin);
  p.c_egr = fixed_vector<3>(egr, "c_egr");
  if (!(p.c_egr[0] < 0)) egr.fail("c_egr", "a concave parabola (first coefficient < 0)");
  p.tau_degr = egr.number_in("tau_degr", 0, 10);
  p.tau_egr1 = positive(egr, "tau_egr1");
  p.tau_egr2 = positive(egr, "tau_egr2");
  p.K_egr = egr.number("K_egr");
}

// turbine: the VGT's area, efficiency map and actuator.
void read_turbine(const JsonReader& par, EngineParameters& p) {
  const JsonReader tur = par.object("turbine");
  p.A_vgtmax = positive(tur, "A_vgtmax");
  p.R_t = positive(tur, "R_t");
  p.BSR_opt = positive(tur, "BSR_opt");
  p.c_m = fixed_vector<3>(tur, "c_mVec");
  p.w_tlin = positive(tur, "w_tlin");
  if (!(p.w_tlin > p.c_m[1])) tur.fail("w_tlin", "a value above c_mVec[1]");
  p.c_mlin = tur.number("c_mlin");
  p.eta_tmmax = positive(tur, "eta_tmmax");
  p.K_t = positive(tur, "K_t");
  p.c_f1 = tur.number("c_f1");
  p.c_f2 = tur.number("c_f2");
  p.c_vgt1 = positive(tur, "c_vgt1");
  p.c_vgt2 = tur.number("c_vgt2");
  p.tau_vgt = positive(tur, "tau_vgt");
  p.tau_dvgt = tur.number_in("tau_dvgt", 0, 10);
}

// compressor (flow and efficiency maps) and turbo (inertia, initial speed).
void read_compressor_and_turbo(const JsonReader& par, EngineParameters& p) {
  const JsonReader com = par.object("compressor");
  p.R_c = positive(com, "R_c");
  p.c_psi2 = com.number("c_psi2");
  p.c_phi2 = com.number("c_phi2");
  p.c_wpsi = fixed_vector<3>(com, "c_wpsiVec");
  p.c_wphi = fixed_vector<3>(com, "c_wphiVec");
  const Eigen::MatrixXd Q = com.matrix("Q_c", 2, 2);
  p.Q_c = {Q(0, 0), Q(0, 1), Q(1, 0), Q(1, 1)};
  p.eta_cmax = positive(com, "eta_cmax");
  p.w_copt = com.number("w_copt");
  p.pi_copt = com.number("pi_copt");
  p.c_pi = positive(com, "c_pi");

  const JsonReader turbo = par.object("turbo");
  p.J_t = positive(turbo, "J_t");
  p.omega_t_init = positive(turbo, "omega_t_Init");
}

}  // namespace

// Section by section, always in this order (it decides which error a file with several reports).
EngineParameters load_engine_parameters(const fs::path& path) {
  const JsonReader doc = read_document(path);
  EngineParameters p{};
  p.source = path.string();
  read_input_ranges(doc, p);
  const JsonReader par = doc.object("parameters");
  read_gas_and_manifolds(par, p);
  read_cylinder(par, p);
  read_egr(par, p);
  read_turbine(par, p);
  read_compressor_and_turbo(par, p);
  return p;
}

}  // namespace empc::engine
