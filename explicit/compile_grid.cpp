#include "explicit/compile_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "explicit/controller_json.hpp"
#include "mpqp/solver.hpp"

namespace empc::expl {
namespace {

// Bumped whenever the solver, the reduction or the tree would give a different result for the
// same inputs, so that stale cache entries are never read.
constexpr int kCompilerCacheVersion = 1;

// Two independent 64-bit hashes over the same byte stream (FNV-1a and a multiply-rotate mix):
// a 128-bit key, so that an accidental collision between two grid points is out of the question.
class Hasher {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      a_ = (a_ ^ p[i]) * 0x100000001b3ULL;
      b_ = (b_ + p[i] + 1) * 0x9e3779b97f4a7c15ULL;
      b_ ^= b_ >> 29;
    }
  }
  void number(double v) {
    if (v == 0) v = 0;  // -0 and +0 pose the same problem
    bytes(&v, sizeof v);
  }
  void integer(long long v) { bytes(&v, sizeof v); }
  void matrix(const Eigen::MatrixXd& m) {
    integer(m.rows());
    integer(m.cols());
    for (Eigen::Index i = 0; i < m.size(); ++i) number(m.data()[i]);
  }
  std::string hex() const {
    std::ostringstream s;
    s << std::hex << std::setfill('0') << std::setw(16) << a_ << std::setw(16) << b_;
    return s.str();
  }

 private:
  std::uint64_t a_ = 0xcbf29ce484222325ULL, b_ = 0x6a09e667f3bcc909ULL;
};

struct Job {
  mpqp::Problem problem;
  MpcKind kind = MpcKind::Fb;
  std::string key;
  std::vector<int> slots;  // indices into the reports that this job serves
  ExplicitController controller;
  std::vector<double> centres;  // the regions' Chebyshev centres, p per region (for verify)
  ControllerReport report;      // the solved figures (point fields from the first slot)
  bool from_cache = false;
};

std::filesystem::path cache_path(const std::filesystem::path& dir, const std::string& key) {
  return dir / (key + ".json");
}

}  // namespace

std::filesystem::path centres_path(const std::filesystem::path& dir, const std::string& key) {
  return dir / (key + ".centres.f64");
}

std::vector<double> load_centres(const std::filesystem::path& dir, const std::string& key, int p) {
  const std::filesystem::path path = centres_path(dir, key);
  std::error_code ec;
  if (dir.empty() || !std::filesystem::exists(path, ec)) return {};
  const std::string bytes = read_file(path);
  if (p <= 0 || bytes.size() % (sizeof(double) * static_cast<std::size_t>(p)) != 0)
    throw InputError(path.string() + ": expected a whole number of " + std::to_string(p) +
                     "-vectors of little-endian float64");
  std::vector<double> out(bytes.size() / sizeof(double));
  std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

namespace {

nlohmann::json report_json(const ControllerReport& r) {
  return {{"n", r.n},
          {"m", r.m},
          {"p", r.p},
          {"regions", r.regions},
          {"complete", r.complete},
          {"unique_laws", r.unique_laws},
          {"located_regions", r.located_regions},
          {"nodes", r.nodes},
          {"depth", r.depth},
          {"unresolved_leaves", r.unresolved_leaves},
          {"bytes_float64", r.bytes_float64},
          {"bytes_float32", r.bytes_float32},
          {"solve_seconds", r.solve_seconds},
          {"tree_seconds", r.tree_seconds}};
}

void report_from_json(const nlohmann::json& j, ControllerReport& r) {
  r.n = j.at("n");
  r.m = j.at("m");
  r.p = j.at("p");
  r.regions = j.at("regions");
  r.complete = j.at("complete");
  r.unique_laws = j.at("unique_laws");
  r.located_regions = j.at("located_regions");
  r.nodes = j.at("nodes");
  r.depth = j.at("depth");
  r.unresolved_leaves = j.at("unresolved_leaves");
  r.bytes_float64 = j.at("bytes_float64");
  r.bytes_float32 = j.at("bytes_float32");
  r.solve_seconds = j.at("solve_seconds");
  r.tree_seconds = j.at("tree_seconds");
}

// A cache entry that cannot be read is reported and solved again: the cache is an accelerator,
// never a source of truth.
bool load_cached(const std::filesystem::path& dir, Job& job) {
  const std::filesystem::path path = cache_path(dir, job.key);
  std::error_code ec;
  if (dir.empty() || !std::filesystem::exists(path, ec)) return false;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(path));
    if (j.value("format", "") != "empc-controller-cache" || j.value("key", "") != job.key)
      throw InputError(path.string() + ": key 'format': expected an empc-controller-cache entry");
    report_from_json(j.at("report"), job.report);
    job.controller = controller_from_json(j.at("controller"), path.string());
    if (job.controller.p() != job.problem.p())
      throw InputError(path.string() + ": key 'controller': expected " +
                       std::to_string(job.problem.p()) + " parameters");
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compile: ignoring a damaged cache entry (%s)\n", e.what());
    return false;
  }
}

void store_cached(const std::filesystem::path& dir, const Job& job) {
  if (dir.empty()) return;
  const nlohmann::json j = {{"format", "empc-controller-cache"},
                            {"version", kCompilerCacheVersion},
                            {"key", job.key},
                            {"problem", job.problem.name},
                            {"report", report_json(job.report)},
                            {"controller", controller_to_json(job.controller)}};
  write_file_atomic(cache_path(dir, job.key), j.dump());
  write_file_atomic(centres_path(dir, job.key),
                    std::string(reinterpret_cast<const char*>(job.centres.data()),
                                job.centres.size() * sizeof(double)));
}

void solve_job(Job& job, const CompileOptions& o) {
  mpqp::SolverOptions so;
  so.threads = 1;
  so.time_limit = o.time_limit_s;
  so.min_radius = o.min_radius;
  mpqp::SolverStats stats;
  const mpqp::Partition part = mpqp::solve_mpqp(job.problem, so, &stats);
  job.centres.clear();
  for (const mpqp::Region& region : part.regions)
    job.centres.insert(job.centres.end(), region.center.data(),
                       region.center.data() + region.center.size());
  TreeOptions to = o.tree;
  to.threads = 1;
  to.quiet = true;
  TreeBuild tb = compile_explicit(part, 2, o.reduce, to);
  ControllerReport& r = job.report;
  r.n = job.problem.n();
  r.m = job.problem.m();
  r.p = job.problem.p();
  r.regions = static_cast<long>(part.regions.size());
  r.complete = stats.complete;
  r.unique_laws = tb.stats.unique_laws;
  r.located_regions = tb.stats.located_regions;
  r.nodes = tb.stats.nodes;
  r.depth = tb.stats.depth;
  r.unresolved_leaves = tb.stats.unresolved_leaves;
  r.bytes_float64 = tb.stats.bytes_float64;
  r.bytes_float32 = tb.stats.bytes_float32;
  r.solve_seconds = stats.seconds;
  r.tree_seconds = tb.stats.build_seconds;
  job.controller = std::move(tb.controller);
}

}  // namespace

VariantOrder variant_order(const grids::GridPoint& point) {
  VariantOrder out;
  const int count = static_cast<int>(point.tuning.size());
  if (count == 0) return out;
  // Variant 0 holds the set-point; keep it and its nearest neighbour in x_egr.
  std::vector<int> keep = {0};
  if (count > 1) {
    const double x = point.r(1);
    int best = 1;
    auto distance = [&](int v) {
      const grids::TuningVariant& t = point.tuning[static_cast<std::size_t>(v)];
      return std::max({t.x_egr_lo - x, x - t.x_egr_hi, 0.0});
    };
    for (int v = 2; v < count; ++v)
      if (distance(v) < distance(best)) best = v;
    keep.push_back(best);
  }
  std::sort(keep.begin(), keep.end(), [&](int a, int b) {
    return point.tuning[static_cast<std::size_t>(a)].x_egr_lo <
           point.tuning[static_cast<std::size_t>(b)].x_egr_lo;
  });
  out.variants = keep;
  if (keep.size() == 2) out.x_egr_split = point.tuning[static_cast<std::size_t>(keep[1])].x_egr_lo;
  return out;
}

GridNodeTables node_tables(const grids::GridPoint& p) {
  GridNodeTables t;
  t.feasible = p.feasible;
  t.x_ss = p.x_ss;
  t.u_ss = p.u_ss;
  t.A = p.A;
  t.B = p.B;
  t.Bf = p.B_f;
  t.x_egr_split = variant_order(p).x_egr_split;
  return t;
}

std::string controller_key(const mpqp::Problem& q, const CompileOptions& o) {
  Hasher h;
  h.integer(kCompilerCacheVersion);
  for (const Eigen::MatrixXd* m : {&q.H, &q.F, &q.A, &q.B}) h.matrix(*m);
  for (const Eigen::VectorXd* v : {&q.f, &q.b, &q.theta_lb, &q.theta_ub}) h.matrix(*v);
  h.number(o.time_limit_s);
  h.number(o.min_radius);
  h.number(o.reduce.law_rel_tol);
  h.integer(o.reduce.merge);
  h.number(o.tree.side_tol);
  h.number(o.tree.cut_weight);
  h.integer(o.tree.exact_candidates);
  h.integer(o.tree.approx_sample);
  return h.hex();
}

CompileResult compile_grid(const grids::Grid& grid, const CompileOptions& o) {
  Progress setup("compile: formulating", static_cast<long>(grid.points.size()), "points", o.quiet);
  CompileResult out;
  ControllerTable& table = out.table;
  table.speed_rpm = grid.n_e_rpm;
  table.fuel_mg = grid.fuel_mg;
  table.dt_s = grid.dt_s;
  table.u_min = grid.points.at(0).u_min;
  table.u_max = grid.points.at(0).u_max;
  for (const grids::GridPoint& p : grid.points) {
    if ((p.u_min - table.u_min).norm() > 0 || (p.u_max - table.u_max).norm() > 0)
      throw InputError("grid point (" + std::to_string(p.i) + ", " + std::to_string(p.j) +
                       "): key 'u_min'/'u_max': expected the same actuator limits at every point "
                       "(the runtime clamps with one pair)");
    table.nodes.push_back(node_tables(p));
  }

  // Formulate every controller and group identical mpQPs into one job.
  std::vector<Job> jobs;
  std::map<std::string, int> job_of_key;
  for (int kind = 0; kind < 2; ++kind) {  // FB first: the larger problems start first
    const MpcKind k = kind == 0 ? MpcKind::Fb : MpcKind::Ff;
    for (int idx = 0; idx < static_cast<int>(grid.points.size()); ++idx) {
      const grids::GridPoint& gp = grid.points[static_cast<std::size_t>(idx)];
      for (int v : variant_order(gp).variants) {
        const PointModel model = point_model(grid, idx, v, o.formulation);
        mpqp::Problem problem = build_mpqp(k, model, model.design).problem;
        ControllerReport r;
        r.point = idx;
        r.variant = v;
        r.kind = k;
        r.name = problem.name;
        r.key = controller_key(problem, o);
        const auto [it, fresh] = job_of_key.emplace(r.key, static_cast<int>(jobs.size()));
        if (fresh) {
          Job job;
          job.problem = std::move(problem);
          job.kind = k;
          job.key = r.key;
          jobs.push_back(std::move(job));
        }
        jobs[static_cast<std::size_t>(it->second)].slots.push_back(
            static_cast<int>(out.controllers.size()));
        out.controllers.push_back(std::move(r));
      }
      if (kind == 0) setup.tick();
    }
  }
  setup.finish(std::to_string(jobs.size()) + " distinct mpQPs for " +
               std::to_string(out.controllers.size()) + " controllers");
  out.jobs = static_cast<int>(jobs.size());

  if (!o.cache_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.cache_dir, ec);
    if (ec)
      throw InputError(o.cache_dir.string() + ": cannot create the cache directory (" +
                       ec.message() + ")");
  }
  std::vector<int> todo;
  for (int i = 0; i < static_cast<int>(jobs.size()); ++i)
    if (load_cached(o.cache_dir, jobs[static_cast<std::size_t>(i)]))
      jobs[static_cast<std::size_t>(i)].from_cache = true;
    else
      todo.push_back(i);

  Progress progress("compile", static_cast<long>(todo.size()), "mpQPs", o.quiet);
  std::atomic<long> regions{0};
  std::mutex error_mutex;
  std::string first_error;
  parallel_for(
      todo.size(),
      [&](std::size_t t) {
        Job& job = jobs[static_cast<std::size_t>(todo[t])];
        try {
          solve_job(job, o);
          store_cached(o.cache_dir, job);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (first_error.empty()) first_error = job.problem.name + ": " + e.what();
          return;
        }
        regions += job.report.regions;
        progress.tick(std::to_string(regions.load()) + " regions");
      },
      o.threads);
  progress.finish(std::to_string(regions.load()) + " regions");
  if (!first_error.empty()) throw InputError("compile: " + first_error);
  out.jobs_solved = static_cast<int>(todo.size());

  // Slots in formulation order, so each node's variants land in variant_order's order.
  std::vector<int> job_of(out.controllers.size(), -1);
  for (int j = 0; j < static_cast<int>(jobs.size()); ++j)
    for (int slot : jobs[static_cast<std::size_t>(j)].slots)
      job_of[static_cast<std::size_t>(slot)] = j;
  std::vector<bool> served(jobs.size(), false);
  for (std::size_t c = 0; c < out.controllers.size(); ++c) {
    Job& job = jobs[static_cast<std::size_t>(job_of[c])];
    ControllerReport& r = out.controllers[c];
    ControllerReport figures = job.report;
    figures.point = r.point;
    figures.variant = r.variant;
    figures.kind = r.kind;
    figures.name = r.name;
    figures.key = r.key;
    figures.cached = job.from_cache || served[static_cast<std::size_t>(job_of[c])];
    served[static_cast<std::size_t>(job_of[c])] = true;
    r = figures;
    GridNodeTables& node = table.nodes[static_cast<std::size_t>(r.point)];
    (r.kind == MpcKind::Fb ? node.fb : node.ff).push_back(job.controller);
  }
  out.seconds = setup.elapsed_seconds();
  return out;
}

}  // namespace empc::expl
