// `empc mpqp solve | check | plot | generate` and `empc bench mpqp`: the offline mpQP solver on a
// problem file, the checks of a partition against its problem, 2-D slices of a partition, random
// air-path problems (mpqp/airpath_mpc.hpp), and the solver on the generated benchmark set.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <ostream>
#include <sstream>

#include "common/error.hpp"
#include "common/progress.hpp"
#include "explicit/formulate/mpc_mpqp.hpp"
#include "explicit/formulate/point_from_grid.hpp"
#include "grids/grid.hpp"
#include "mpqp/airpath_mpc.hpp"
#include "mpqp/benchmarks.hpp"
#include "mpqp/check.hpp"
#include "mpqp/partition_io.hpp"
#include "mpqp/problem.hpp"
#include "mpqp/slice.hpp"
#include "mpqp/solver.hpp"
#include "tools/cli/app.hpp"
#include "tools/plot/plot.hpp"

namespace empc::cli {

namespace {

namespace fs = std::filesystem;
using namespace empc::mpqp;

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void run_solve(const fs::path& in, const fs::path& out, double time_limit, unsigned threads,
               bool quiet, const Output& o) {
  const Problem P = load_problem(in);
  Progress progress("mpqp solve", 0, "regions", quiet || o.json());
  SolverOptions opt;
  opt.threads = threads;
  opt.time_limit = time_limit;
  opt.on_progress = [&](long regions, long left, double) {
    progress.note(std::to_string(regions) + " regions found, " + std::to_string(left) +
                  " candidates left");
  };
  SolverStats st;
  const Partition part = solve_mpqp(P, opt, &st);
  progress.finish(std::to_string(part.regions.size()) + " regions");
  if (!st.complete)
    throw Exit(kExitFailure, "empc mpqp solve: stopped at the time limit (" +
                                 fmt("%.0f", time_limit) + " s) with " +
                                 std::to_string(part.regions.size()) + " regions; nothing written");
  save_partition(part, out);
  o.text() << in.string() << ": n=" << P.n() << " m=" << P.m() << " p=" << P.p() << ", "
           << part.regions.size() << " regions in " << fmt("%.2f", st.seconds) << " s ("
           << st.lower_dimensional << " lower-dimensional candidates dropped, " << st.licq_failures
           << " LICQ failures, " << st.qp_steps << " facets decided by a QP), written to "
           << out.string() << "\n";
  o.emit({{"regions", part.regions.size()},
          {"seconds", st.seconds},
          {"n", P.n()},
          {"m", P.m()},
          {"p", P.p()},
          {"candidates", st.candidates},
          {"lower_dimensional", st.lower_dimensional},
          {"licq_failures", st.licq_failures},
          {"qp_steps", st.qp_steps},
          {"output", out.string()}});
}

void run_check(const fs::path& part_file, const fs::path& prob_file, long samples,
               std::uint64_t seed, double tol, unsigned threads, long max_lps,
               OverlapMethod overlap, bool quiet, const Output& o) {
  const Partition part = load_partition(part_file);
  const Problem P = load_problem(prob_file);
  if (part.theta_lb.size() != P.theta_lb.size() || part.theta_lb != P.theta_lb ||
      part.theta_ub != P.theta_ub)
    throw InputError(part_file.string() + ": key 'theta_lb': expected the parameter box of " +
                     prob_file.string());
  for (const Region& r : part.regions)
    if (r.K.rows() != P.n())
      throw InputError(part_file.string() + ": key 'n': expected " + std::to_string(P.n()) +
                       " decision variables as in " + prob_file.string());
  CheckOptions opt;
  opt.samples = samples;
  opt.seed = seed;
  opt.tol = tol;
  opt.threads = threads;
  opt.max_overlap_pairs = max_lps;
  opt.overlap_method = overlap;
  opt.progress = !quiet;  // phase times on stderr
  const CheckReport rep = check_partition(part, P, opt);
  std::ostream& t = o.text();
  t << part_file.string() << ": " << rep.regions << " regions, " << rep.samples << " samples ("
    << rep.infeasible << " infeasible), " << rep.uncovered << " uncovered, max error "
    << fmt("%.2e", rep.max_error) << " (centres " << fmt("%.2e", rep.max_center_error) << "), "
    << rep.overlaps << " overlaps in " << rep.overlap_candidate_pairs << " candidate pairs ("
    << rep.overlap_pairs_separated << " separated, " << rep.overlap_pairs_tested << " by LP"
    << (rep.overlap_proof.contains("far_facets")
            ? ", " + rep.overlap_proof["unmatched_far_facets"].dump() + " of " +
                  rep.overlap_proof["far_facets"].dump() + " far facets unmatched by the proof"
            : "")
    << ")" << (rep.overlap_check_complete ? "" : " (pair budget reached)") << ", "
    << rep.discontinuities << " discontinuities in " << rep.facets_tested << " facets (max jump "
    << fmt("%.2e", rep.max_jump) << ", " << fmt("%.2e", rep.max_unexplained_jump)
    << " beyond the facets' misfit), " << fmt("%.1f", rep.seconds) << " s\n";
  for (const auto& f : rep.failures) t << "FAIL: " << f << "\n";
  if (rep.ok())
    t << (rep.overlap_check_complete
              ? "OK\n"
              : "OK, except that overlaps are not proved absent: the LP budget (--max-overlap-lps) "
                "ended the overlap check\n");
  o.emit(rep.to_json());
  if (!rep.ok()) throw Exit(kExitFailure, "");
}

// "theta2=0,theta3=0.5" -> values; indices are 0-based.
Eigen::VectorXd parse_slice(const std::string& spec, const Partition& part) {
  Eigen::VectorXd th = 0.5 * (part.theta_lb + part.theta_ub);
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (item.rfind("theta", 0) != 0 || eq == std::string::npos)
      throw Exit(kExitUsage,
                 "empc mpqp plot: --slice expects 'theta<i>=<value>,...', got '" + item + "'");
    int idx = -1;
    double v = 0;
    try {
      idx = std::stoi(item.substr(5, eq - 5));
      v = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
      throw Exit(kExitUsage, "empc mpqp plot: cannot read '" + item + "' in --slice");
    }
    if (idx < 0 || idx >= th.size())
      throw Exit(kExitUsage, "empc mpqp plot: theta index " + std::to_string(idx) + " outside 0.." +
                                 std::to_string(th.size() - 1));
    th(idx) = v;
  }
  return th;
}

void run_plot(const fs::path& part_file, const std::string& slice, const std::string& axes,
              const fs::path& png, const Output& o) {
  const Partition part = load_partition(part_file);
  const int p = static_cast<int>(part.theta_lb.size());
  int ax = 0, ay = 1;
  if (std::sscanf(axes.c_str(), "%d,%d", &ax, &ay) != 2 || ax < 0 || ay < 0 || ax >= p || ay >= p ||
      ax == ay)
    throw Exit(kExitUsage, "empc mpqp plot: --axes expects two different indices 'i,j' in 0.." +
                               std::to_string(p - 1) + ", got '" + axes + "'");
  if (p < 2) throw Exit(kExitUsage, "empc mpqp plot: the partition has fewer than 2 parameters");
  const Eigen::VectorXd th = parse_slice(slice, part);
  const std::vector<SlicePolygon> polys = slice_partition(part, th, ax, ay);
  std::vector<plot::Polygon> shapes;
  double covered = 0;
  for (const SlicePolygon& sp : polys) {
    shapes.push_back({sp.x, sp.y, static_cast<double>(sp.region)});
    covered += sp.area;
  }
  std::ostringstream title;
  title << (part.name.empty() ? part_file.filename().string() : part.name) << ": " << polys.size()
        << " regions in the slice";
  plot::polygons(png, title.str(), "theta" + std::to_string(ax), "theta" + std::to_string(ay),
                 shapes);
  const double box =
      (part.theta_ub(ax) - part.theta_lb(ax)) * (part.theta_ub(ay) - part.theta_lb(ay));
  o.text() << png.string() << ": " << polys.size() << " regions meet the slice, covering "
           << fmt("%.1f", 100.0 * covered / box) << " % of its box\n";
  o.emit(
      {{"polygons", polys.size()}, {"covered_fraction", covered / box}, {"output", png.string()}});
}

// The real FB and FF mpQPs of some grid points (the compiler's default design).
std::vector<BenchmarkCase> grid_cases(const fs::path& grid_file, const std::string& points) {
  const grids::Grid grid = grids::load_grid(grid_file);
  std::vector<BenchmarkCase> out;
  std::stringstream ss(points);
  std::string item;
  while (std::getline(ss, item, ',')) {
    int index = -1;
    try {
      index = std::stoi(item);
    } catch (const std::exception&) {
      throw Exit(kExitUsage, "empc bench mpqp: --points expects grid indices, got '" + item + "'");
    }
    if (index < 0 || index >= static_cast<int>(grid.points.size()))
      throw Exit(kExitUsage, "empc bench mpqp: grid point " + item + " outside 0.." +
                                 std::to_string(grid.points.size() - 1));
    const expl::PointModel model = expl::point_model(grid, index, 0, expl::FormulationOptions{});
    for (expl::MpcKind kind : {expl::MpcKind::Fb, expl::MpcKind::Ff}) {
      expl::CondensedMpc c =
          kind == expl::MpcKind::Fb ? expl::build_fb_mpqp(model) : expl::build_ff_mpqp(model);
      c.problem.name = "grid point " + item + " " + expl::to_string(kind);
      out.push_back({"grid", std::move(c.problem)});
    }
  }
  return out;
}

void run_bench(bool quick, double time_limit, unsigned threads, const std::string& filter,
               const std::string& grid_file, const std::string& points, const std::string& save_dir,
               const Output& o) {
  std::vector<BenchmarkCase> set;
  std::vector<BenchmarkCase> all = benchmark_set(quick);
  if (!grid_file.empty())
    for (BenchmarkCase& bc : grid_cases(grid_file, points)) all.push_back(std::move(bc));
  for (BenchmarkCase& bc : all)
    if (filter.empty() || bc.problem.name.find(filter) != std::string::npos)
      set.push_back(std::move(bc));
  if (set.empty())
    throw Exit(kExitUsage,
               "empc bench mpqp: no benchmark problem matches --filter '" + filter + "'");
  std::ostream& t = o.text();
  t << "problem                                             n    m   p   regions   seconds  "
       "cpu_s  regions/s\n";
  nlohmann::json rows = nlohmann::json::array();
  long total_regions = 0;
  double total_seconds = 0;
  std::string largest;
  long largest_regions = -1;
  for (const BenchmarkCase& bc : set) {
    if (!save_dir.empty()) {
      std::string file;
      for (char ch : bc.problem.name)
        file += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
      save_problem(bc.problem, fs::path(save_dir) / (file + ".json"));
    }
    SolverOptions opt;
    opt.threads = threads;
    opt.time_limit = time_limit;
    SolverStats st;
    const std::clock_t c0 = std::clock();
    const Partition part = solve_mpqp(bc.problem, opt, &st);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const long nreg = static_cast<long>(part.regions.size());
    const double rate = st.seconds > 0 ? nreg / st.seconds : 0.0;
    char line[256];
    std::snprintf(line, sizeof line, "%-48s %4d %4d %3d %9s %9s %6.2f %10.0f\n",
                  bc.problem.name.c_str(), bc.problem.n(), bc.problem.m(), bc.problem.p(),
                  (st.complete ? std::to_string(nreg) : ">=" + std::to_string(nreg)).c_str(),
                  st.complete ? fmt("%.3f", st.seconds).c_str() : "timeout", cpu, rate);
    t << line << std::flush;
    rows.push_back({{"name", bc.problem.name},
                    {"group", bc.group},
                    {"n", bc.problem.n()},
                    {"m", bc.problem.m()},
                    {"p", bc.problem.p()},
                    {"regions", nreg},
                    {"seconds", st.seconds},
                    {"cpu_seconds", cpu},
                    {"complete", st.complete},
                    {"timeout", !st.complete},
                    {"regions_per_second", rate},
                    {"candidates", st.candidates},
                    {"lps", st.lps},
                    {"exact_lps", st.exact_lps},
                    {"qp_steps", st.qp_steps}});
    total_regions += nreg;
    total_seconds += st.seconds;
    if (st.complete && nreg > largest_regions) {
      largest_regions = nreg;
      largest = bc.problem.name;
    }
  }
  const double rate = total_seconds > 0 ? total_regions / total_seconds : 0.0;
  t << "total: " << total_regions << " regions in " << fmt("%.1f", total_seconds) << " s ("
    << fmt("%.0f", rate) << " regions/s); largest solved within " << fmt("%g", time_limit) << " s: "
    << (largest_regions < 0 ? std::string("none")
                            : largest + " (" + std::to_string(largest_regions) + " regions)")
    << "\n";
  o.emit({{"problems", rows},
          {"total_regions", total_regions},
          {"total_seconds", total_seconds},
          {"regions_per_second", rate},
          {"time_limit", time_limit},
          {"largest_solved", largest},
          {"largest_solved_regions", largest_regions}});
}

void run_generate(std::uint64_t seed, const RandomAirpathOptions& ro, const fs::path& out,
                  const Output& o) {
  const Problem P = condense_airpath(random_airpath(seed, ro));
  save_problem(P, out);
  o.text() << out.string() << ": " << P.name << ", n=" << P.n() << " m=" << P.m() << " p=" << P.p()
           << "\n";
  o.emit({{"file", out.string()}, {"name", P.name}, {"n", P.n()}, {"m", P.m()}, {"p", P.p()}});
}

// `empc mpqp check`.
void register_check(CLI::App* mp) {
  CLI::App* c = mp->add_subcommand("check", "Check a partition against its problem");
  auto part = std::make_shared<std::string>();
  auto prob = std::make_shared<std::string>();
  auto samples = std::make_shared<long>(100000);
  auto seed = std::make_shared<std::uint64_t>(1);
  auto tol = std::make_shared<double>(CheckOptions{}.tol);
  auto threads = std::make_shared<unsigned>(0);
  auto max_lps = std::make_shared<long>(CheckOptions{}.max_overlap_pairs);
  auto overlap = std::make_shared<std::string>("adjacency");
  auto quiet = std::make_shared<bool>(false);
  auto json = std::make_shared<bool>(false);
  c->add_option("partition", *part, "partition file")->required()->check(CLI::ExistingFile);
  c->add_option("problem", *prob, "problem file")->required()->check(CLI::ExistingFile);
  c->add_option("--samples", *samples, "sampled parameters")->capture_default_str();
  c->add_option("--seed", *seed, "sampling seed")->capture_default_str();
  c->add_option("--tol", *tol, "optimality tolerance (relative)")->capture_default_str();
  c->add_option("--threads", *threads, "worker threads (default: all cores)");
  c->add_option("--max-overlap-lps", *max_lps,
                "pairs of regions tested by LP for overlap at most (a safety limit; beyond it "
                "the overlap check is reported incomplete)")
      ->capture_default_str();
  c->add_option("--overlap", *overlap,
                "how overlaps are ruled out: 'adjacency' (a proof from the regions' facets, LPs "
                "only on the pairs it cannot clear) or 'lp' (an LP per pair of regions whose "
                "bounding boxes meet); both give the same figures")
      ->check(CLI::IsMember({"adjacency", "lp"}))
      ->capture_default_str();
  c->add_flag("--quiet", *quiet, "no phase times on stderr");
  c->add_flag("--json", *json, "print a JSON report on stdout");
  c->callback([=] {
    run_check(*part, *prob, *samples, *seed, *tol, *threads, *max_lps,
              *overlap == "lp" ? OverlapMethod::Lp : OverlapMethod::Adjacency, *quiet,
              Output(*json));
  });
}

}  // namespace

void register_mpqp(CLI::App& app) {
  CLI::App* mp = app.add_subcommand("mpqp", "The offline multiparametric QP solver");
  mp->require_subcommand(1);
  {
    CLI::App* s = mp->add_subcommand("solve", "Solve an mpQP problem file into a partition");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto limit = std::make_shared<double>(0.0);
    auto threads = std::make_shared<unsigned>(0);
    auto quiet = std::make_shared<bool>(false);
    auto json = std::make_shared<bool>(false);
    s->add_option("problem", *in, "problem file (JSON: H, f, F, A, b, B, theta_lb, theta_ub)")
        ->required()
        ->check(CLI::ExistingFile);
    s->add_option("-o,--output", *out, "partition file to write")->required();
    s->add_option("--time-limit", *limit, "give up after this many seconds (0: none)");
    s->add_option("--threads", *threads, "worker threads (default: all cores)");
    s->add_flag("--quiet", *quiet, "no progress lines");
    s->add_flag("--json", *json, "print a JSON report on stdout");
    s->callback([=] { run_solve(*in, *out, *limit, *threads, *quiet, Output(*json)); });
  }
  register_check(mp);
  {
    CLI::App* pl = mp->add_subcommand("plot", "PNG of a 2-D slice of a partition");
    auto part = std::make_shared<std::string>();
    auto slice = std::make_shared<std::string>();
    auto axes = std::make_shared<std::string>("0,1");
    auto out = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    pl->add_option("partition", *part, "partition file")->required()->check(CLI::ExistingFile);
    pl->add_option("--slice", *slice,
                   "fixed parameters, e.g. \"theta2=0,theta3=0.5\" (0-based; others at the box "
                   "centre)");
    pl->add_option("--axes", *axes, "the two plotted parameters, e.g. 0,1")->capture_default_str();
    pl->add_option("-o,--output", *out, "PNG to write")->required();
    pl->add_flag("--json", *json, "print a JSON report on stdout");
    pl->callback([=] { run_plot(*part, *slice, *axes, *out, Output(*json)); });
  }
  {
    CLI::App* g = mp->add_subcommand("generate", "Write a random air-path mpQP (seeded)");
    auto seed = std::make_shared<std::uint64_t>(1);
    auto ro = std::make_shared<RandomAirpathOptions>();
    auto out = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    g->add_option("--seed", *seed, "generator seed")->capture_default_str();
    g->add_option("--min-blocks", ro->min_blocks, "fewest move blocks")->capture_default_str();
    g->add_option("--max-blocks", ro->max_blocks, "most move blocks")->capture_default_str();
    g->add_option("--min-horizon", ro->min_horizon, "shortest horizon")->capture_default_str();
    g->add_option("--max-horizon", ro->max_horizon, "longest horizon")->capture_default_str();
    g->add_option("--max-state-steps", ro->max_state_steps, "most constrained steps")
        ->capture_default_str();
    g->add_option("-o,--output", *out, "problem file to write")->required();
    g->add_flag("--json", *json, "print a JSON report on stdout");
    g->callback([=] { run_generate(*seed, *ro, *out, Output(*json)); });
  }
}

void register_bench_mpqp(CLI::App& bench) {
  CLI::App* b =
      bench.add_subcommand("mpqp", "The offline mpQP solver on a generated benchmark set");
  auto quick = std::make_shared<bool>(false);
  auto limit = std::make_shared<double>(60.0);
  auto threads = std::make_shared<unsigned>(0);
  auto json = std::make_shared<bool>(false);
  auto filter = std::make_shared<std::string>();
  b->add_flag("--quick", *quick, "a short subset");
  b->add_option("--filter", *filter, "only the problems whose name contains this text");
  auto grid = std::make_shared<std::string>();
  auto points = std::make_shared<std::string>("50,20,80");
  b->add_option("--grid", *grid,
                "grid file (empc grid build): adds the FB and FF mpQPs of --points")
      ->check(CLI::ExistingFile);
  b->add_option("--points", *points, "grid point indices for --grid")->capture_default_str();
  auto save = std::make_shared<std::string>();
  b->add_option("--save-problems", *save, "also write each problem file into this directory")
      ->check(CLI::ExistingDirectory);
  b->add_option("--time-limit", *limit, "seconds per problem before it counts as a timeout")
      ->capture_default_str();
  b->add_option("--threads", *threads, "worker threads (default: all cores)");
  b->add_flag("--json", *json, "print a JSON report on stdout");
  b->callback(
      [=] { run_bench(*quick, *limit, *threads, *filter, *grid, *points, *save, Output(*json)); });
}

}  // namespace empc::cli
