#include "explicit/verify/verify_grid.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <random>

#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "empc/empc.h"
#include "mpqp/qp_dense.hpp"

namespace empc::expl {
namespace {

// float32 blobs: an error is looked at twice only above this (in the move error's units, % of
// travel), so the 2 p extra QP solves are spent where float32 went visibly wrong, not on the
// ~1e-3 % rounding every float32 move carries.
constexpr double kFloat32SteepCheckAbove = 0.1;
// How far theta's float32 rounding reaches, per parameter, as a fraction of |theta_k| plus the
// box's half-width: a split's side test sums p + 1 products of float32-rounded coefficients
// (each off by up to 2^-24 = 6e-8 relative), so about 16 of those roundings.
constexpr double kFloat32Reach = 1e-6;

}  // namespace

namespace {

struct Runtime {
  empc_ctrl ctrl{};
  explicit Runtime(const std::vector<std::uint8_t>& blob, const char* what) {
    const empc_status s = empc_init(&ctrl, blob.data(), blob.size());
    if (s != EMPC_OK)
      throw InputError(std::string(what) + ": the runtime rejects the blob (" +
                       empc_status_name(s) + ")");
  }
};

void check_axes(const Runtime& rt, const grids::Grid& grid, const char* what) {
  empc_info info{};
  empc_get_info(&rt.ctrl, &info);
  if (info.n_speed != grid.n_e_rpm.size() || info.n_fuel != grid.fuel_mg.size() ||
      info.speed_min != grid.n_e_rpm.front() || info.speed_max != grid.n_e_rpm.back() ||
      info.fuel_min != grid.fuel_mg.front() || info.fuel_max != grid.fuel_mg.back())
    throw InputError(std::string(what) +
                     ": expected a blob compiled from this grid (its axes differ)");
}

// The exact first move at theta (explicit/verify/verify_independent.hpp); false where there is none
// or CGAL cannot answer.
bool exact_move(const mpqp::Problem& q, const Eigen::VectorXd& theta, Eigen::Vector2d& out) {
  try {
    const std::optional<Eigen::Vector2d> m = exact_first_move(q, theta);
    if (m) out = *m;
    return m.has_value();
  } catch (const std::runtime_error&) {
    return false;
  }
}

double move_error(const double* u, const Eigen::Vector2d& ref) {
  const double scale = std::max(1.0, ref.cwiseAbs().maxCoeff());
  return std::max(std::abs(u[0] - ref(0)), std::abs(u[1] - ref(1))) / scale;
}

// The check at the centres of the independent enumeration, the blob evaluated by the runtime.
IndependentCheck independent_check(const Runtime& rt, int point, std::uint32_t kind, int slot,
                                   const mpqp::Problem& q, const VerifyOptions& o) {
  const FirstMove blob = [&](const Eigen::VectorXd& theta) {
    double u[2];
    if (empc_eval_node(&rt.ctrl, static_cast<std::uint32_t>(point), kind,
                       static_cast<std::uint32_t>(slot), theta.data(), u, nullptr) != EMPC_OK)
      throw InputError("the runtime could not evaluate the controller");
    return Eigen::Vector2d(u[0], u[1]);
  };
  return check_independent(q, blob, o.tol, o.independent_max_candidates);
}

nlohmann::json left_out_list(const std::vector<LeftOutRegion>& regions) {
  nlohmann::json out = nlohmann::json::array();
  for (const LeftOutRegion& r : regions) out.push_back(left_out_json(r));
  return out;
}

}  // namespace

nlohmann::json VerifyReport::to_json() const {
  nlohmann::json per = nlohmann::json::array();
  for (const ControllerCheck& c : per_controller) {
    per.push_back(
        {{"point", c.point},
         {"variant", c.variant},
         {"kind", to_string(c.kind)},
         {"samples", c.samples},
         {"infeasible", c.infeasible},
         {"uncovered", c.uncovered},
         {"centres", c.centres},
         {"uncovered_steep", c.uncovered_steep},
         {"double_qp_overruled", c.double_qp_overruled},
         {"max_error", c.max_error},
         {"max_error_not_steep", c.max_error_not_steep},
         {"float32_max_error", c.float32_max_error},
         {"float32_max_error_not_steep", c.float32_max_error_not_steep},
         {"worst", c.worst_theta.size() == 0
                       ? nlohmann::json(nullptr)
                       : nlohmann::json{{"theta", std::vector<double>(
                                                      c.worst_theta.data(),
                                                      c.worst_theta.data() + c.worst_theta.size())},
                                        {"explicit", {c.worst_explicit(0), c.worst_explicit(1)}},
                                        {"qp", {c.worst_qp(0), c.worst_qp(1)}},
                                        {"steep", c.worst_steep}}}});
    if (independent) per.back()["independent"] = independent_json(c.independent);
    per.back()["left_out"] = left_out_list(c.left_out);
  }
  return {{"points", points},
          {"controllers", controllers},
          {"samples", samples},
          {"infeasible", infeasible},
          {"uncovered", uncovered},
          {"uncovered_steep", uncovered_steep},
          {"double_qp_overruled", double_qp_overruled},
          {"max_error_not_steep", max_error_not_steep},
          {"centres", centres},
          {"controllers_without_centres", controllers_without_centres},
          {"max_error", max_error},
          {"float32_max_error",
           float32_max_error < 0 ? nlohmann::json(nullptr) : nlohmann::json(float32_max_error)},
          {"float32_max_error_not_steep", float32_max_error < 0
                                              ? nlohmann::json(nullptr)
                                              : nlohmann::json(float32_max_error_not_steep)},
          {"seconds", seconds},
          {"independent", independent},
          {"independent_centres", independent_centres},
          {"independent_wrong", independent_wrong},
          {"independent_skipped", independent_skipped},
          {"independent_max_error", independent_max_error},
          {"independent_seconds", independent_seconds},
          {"left_out_regions", left_out_regions},
          {"left_out_max_error", left_out_max_error},
          {"per_controller", per}};
}

namespace {

// One controller of the blob: a grid point, its variant and kind, and its slot (0 or 1 in the
// blob's variant order).
struct Item {
  int point, variant, slot;
  MpcKind kind;
};

// Every controller, FB before FF and grid points in order: the report's per_controller order.
std::vector<Item> controller_items(const grids::Grid& grid) {
  std::vector<Item> items;
  for (int kind = 0; kind < 2; ++kind)
    for (int idx = 0; idx < static_cast<int>(grid.points.size()); ++idx) {
      const VariantOrder vo = variant_order(grid.points[static_cast<std::size_t>(idx)]);
      for (int s = 0; s < static_cast<int>(vo.variants.size()); ++s)
        items.push_back({idx, vo.variants[static_cast<std::size_t>(s)], s,
                         kind == 0 ? MpcKind::Fb : MpcKind::Ff});
    }
  return items;
}

// The checks of one controller against its mpQP's online QP, in named steps: a sample or a centre
// (check_at), judged against the QP's own steepness there (qp_moves_within, float32_steep).
class ControllerChecker {
 public:
  ControllerChecker(const Runtime& rt, const Runtime* rt32, const Item& it, const mpqp::Problem& q,
                    const VerifyOptions& o, ControllerCheck& c)
      : rt_(rt),
        rt32_(rt32),
        it_(it),
        q_(q),
        o_(o),
        c_(c),
        qp_(q.H, q.A),
        half_(0.5 * (q.theta_ub - q.theta_lb)),
        step64_(o.resolution * half_) {}

  // o.samples points drawn uniformly over Theta, from the controller's own seed.
  void check_samples(std::size_t t) {
    std::mt19937_64 rng(o_.seed * 1000003u + t);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const int p = q_.p();
    Eigen::VectorXd theta(p);
    for (long s = 0; s < o_.samples; ++s) {
      for (int k = 0; k < p; ++k)
        theta(k) = q_.theta_lb(k) + unit(rng) * (q_.theta_ub(k) - q_.theta_lb(k));
      check_at(theta, &c_.samples);
    }
  }

  // The regions' Chebyshev centres the compile cached (none if the cache lacks them).
  void check_centres() {
    const int p = q_.p();
    const auto named =
        o_.centre_keys.find({it_.point, it_.variant, it_.kind == MpcKind::Fb ? 0 : 1});
    const std::vector<double> centres = load_centres(
        o_.compile.cache_dir,
        named != o_.centre_keys.end() ? named->second : controller_key(q_, o_.compile), p);
    for (std::size_t k = 0; k + static_cast<std::size_t>(p) <= centres.size();
         k += static_cast<std::size_t>(p))
      check_at(Eigen::Map<const Eigen::VectorXd>(centres.data() + k, p), &c_.centres);
  }

 private:
  std::uint32_t kind() const { return it_.kind == MpcKind::Fb ? 0u : 1u; }

  // Whether the QP's first move changes by at least `e` within `step` of theta (one parameter at
  // a time, both ways; cold starts, the warm start is left alone).
  bool qp_moves_within(const Eigen::VectorXd& theta, const Eigen::Vector2d& ref, double e,
                       const Eigen::VectorXd& step) const {
    for (int k = 0; k < q_.p(); ++k)
      for (double sign : {-1.0, 1.0}) {
        Eigen::VectorXd th = theta;
        th(k) += sign * step(k);
        const mpqp::QpResult r = qp_.solve(q_.f + q_.F * th, q_.b + q_.B * th, {});
        if (r.status != mpqp::QpStatus::Optimal) continue;
        const Eigen::Vector2d v = r.z.head<2>();
        const double d = (v - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff());
        if (d >= e) return true;
      }
    return false;
  }

  // A float32 blob's planes and laws are rounded to float32: its error is judged against what the
  // QP's move does within that rounding of theta (see kFloat32Reach).
  bool float32_steep(const Eigen::VectorXd& theta, const Eigen::Vector2d& ref, double e) const {
    if (!(e > kFloat32SteepCheckAbove)) return false;
    const Eigen::VectorXd step = kFloat32Reach * (theta.cwiseAbs() + half_);
    return qp_moves_within(theta, ref, e, step);
  }

  // The blob's move at theta through the runtime `rt`; false if the runtime refuses.
  bool eval(const Runtime& rt, const Eigen::VectorXd& theta, double* u) const {
    return empc_eval_node(&rt.ctrl, static_cast<std::uint32_t>(it_.point), kind(),
                          static_cast<std::uint32_t>(it_.slot), theta.data(), u,
                          nullptr) == EMPC_OK;
  }

  // One theta: the blob's move against the QP's, counted in *counter, the errors into c_.
  void check_at(const Eigen::VectorXd& theta, long* counter) {
    const mpqp::QpResult r = qp_.solve(q_.f + q_.F * theta, q_.b + q_.B * theta, warm_);
    if (r.status != mpqp::QpStatus::Optimal) {
      ++c_.infeasible;
      return;
    }
    warm_ = r.active;
    ++*counter;
    Eigen::Vector2d ref = r.z.head<2>();
    double u[2];
    if (!eval(rt_, theta, u)) throw InputError("the runtime could not evaluate the controller");
    double e = move_error(u, ref);
    if (!(e <= o_.tol)) {
      // A second opinion before the sample counts against the blob: the exact QP on the exactly
      // formed right-hand side (on an ill-conditioned active set the double QP's own rounding
      // exceeds the tolerance).
      Eigen::Vector2d exact;
      if (exact_move(q_, theta, exact)) {
        ++c_.double_qp_overruled;
        ref = exact;
        e = move_error(u, ref);
      }
    }
    record(theta, u, ref, e);
    if (rt32_ && eval(*rt32_, theta, u)) {
      const double e32 = move_error(u, ref);
      c_.float32_max_error = std::max(c_.float32_max_error, e32);
      if (!float32_steep(theta, ref, e32))
        c_.float32_max_error_not_steep = std::max(c_.float32_max_error_not_steep, e32);
    }
  }

  // The float64 blob's error e at theta (move u, reference ref) into the counts and the worst.
  void record(const Eigen::VectorXd& theta, const double* u, const Eigen::Vector2d& ref, double e) {
    const bool bad = !(e <= o_.tol);
    const bool steep = bad && qp_moves_within(theta, ref, e, step64_);
    if (bad) ++c_.uncovered;
    if (steep) ++c_.uncovered_steep;
    if (!steep) c_.max_error_not_steep = std::max(c_.max_error_not_steep, e);
    if (e > c_.max_error || c_.worst_theta.size() == 0) {
      c_.max_error = std::max(c_.max_error, e);
      c_.worst_theta = theta;
      c_.worst_explicit = Eigen::Vector2d(u[0], u[1]);
      c_.worst_qp = ref;
      c_.worst_steep = steep;
    }
  }

  const Runtime& rt_;
  const Runtime* rt32_;
  const Item& it_;
  const mpqp::Problem& q_;
  const VerifyOptions& o_;
  ControllerCheck& c_;
  const mpqp::DenseQp qp_;
  const Eigen::VectorXd half_;    // Theta's half-widths
  const Eigen::VectorXd step64_;  // the resolution of theta, per parameter
  std::vector<int> warm_;         // the last optimal active set, the next QP's warm start
};

// One controller's checks into c; returns the independent check's seconds (0 without it).
double check_controller(const grids::Grid& grid, const Runtime& rt, const Runtime* rt32,
                        const Item& it, std::size_t t, const VerifyOptions& o, ControllerCheck& c) {
  c.point = it.point;
  c.variant = it.variant;
  c.kind = it.kind;
  c.float32_max_error = rt32 ? 0.0 : -1.0;
  c.float32_max_error_not_steep = c.float32_max_error;
  const PointModel model = point_model(grid, it.point, it.variant, o.compile.formulation);
  const mpqp::Problem q = build_mpqp(it.kind, model, model.design).problem;
  ControllerChecker checker(rt, rt32, it, q, o, c);
  checker.check_samples(t);
  checker.check_centres();
  const std::tuple<int, int, int> id{it.point, it.variant, it.kind == MpcKind::Fb ? 0 : 1};
  if (const auto lo = o.left_out.find(id); lo != o.left_out.end()) c.left_out = lo->second;
  if (!o.independent) return 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  c.independent = independent_check(rt, it.point, it.kind == MpcKind::Fb ? 0u : 1u, it.slot, q, o);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The per-controller figures summed (counts) or maximized (errors) into the report's totals.
void add_up(VerifyReport& rep, bool float32) {
  for (const ControllerCheck& c : rep.per_controller) {
    rep.samples += c.samples;
    rep.infeasible += c.infeasible;
    rep.uncovered += c.uncovered;
    rep.uncovered_steep += c.uncovered_steep;
    rep.double_qp_overruled += c.double_qp_overruled;
    rep.max_error_not_steep = std::max(rep.max_error_not_steep, c.max_error_not_steep);
    rep.centres += c.centres;
    rep.controllers_without_centres += c.centres == 0;
    rep.max_error = std::max(rep.max_error, c.max_error);
    if (float32) {
      rep.float32_max_error = std::max(rep.float32_max_error, c.float32_max_error);
      rep.float32_max_error_not_steep =
          std::max(rep.float32_max_error_not_steep, c.float32_max_error_not_steep);
    }
    rep.independent_centres += c.independent.centres;
    rep.independent_wrong += c.independent.wrong;
    rep.independent_skipped += c.independent.skipped;
    rep.independent_max_error = std::max(rep.independent_max_error, c.independent.max_error);
    rep.left_out_regions += static_cast<long>(c.left_out.size());
    for (const LeftOutRegion& r : c.left_out)
      rep.left_out_max_error = std::max(rep.left_out_max_error, r.max_error);
  }
}

}  // namespace

VerifyReport verify_blob(const grids::Grid& grid, const std::vector<std::uint8_t>& blob,
                         const std::vector<std::uint8_t>* blob32, const VerifyOptions& o) {
  const Runtime rt(blob, "blob");
  check_axes(rt, grid, "blob");
  std::unique_ptr<Runtime> rt32;
  if (blob32) {
    rt32 = std::make_unique<Runtime>(*blob32, "float32 blob");
    check_axes(*rt32, grid, "float32 blob");
  }
  const std::vector<Item> items = controller_items(grid);

  VerifyReport rep;
  rep.points = static_cast<int>(grid.points.size());
  rep.controllers = static_cast<int>(items.size());
  rep.per_controller.resize(items.size());
  Progress progress("verify", static_cast<long>(items.size()), "controllers", o.quiet);
  std::mutex error_mutex;
  std::string first_error;
  std::vector<double> independent_seconds(items.size(), 0.0);
  parallel_for(
      items.size(),
      [&](std::size_t t) {
        const Item& it = items[t];
        try {
          independent_seconds[t] =
              check_controller(grid, rt, rt32.get(), it, t, o, rep.per_controller[t]);
        } catch (const std::exception& e) {
          // The first failure is reported, naming its controller.
          std::lock_guard<std::mutex> lock(error_mutex);
          if (first_error.empty())
            first_error =
                "point " + std::to_string(it.point) + " " + to_string(it.kind) + ": " + e.what();
        }
        progress.tick();
      },
      o.threads);
  if (!first_error.empty()) throw InputError("verify: " + first_error);
  add_up(rep, rt32 != nullptr);
  rep.independent = o.independent;
  for (double s : independent_seconds) rep.independent_seconds += s;
  rep.seconds = progress.elapsed_seconds();
  progress.finish(std::to_string(rep.samples) + " samples, max error " +
                  std::to_string(rep.max_error));
  return rep;
}

}  // namespace empc::expl
