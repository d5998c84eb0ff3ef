// `empc bench tree`: the point-location schemes side by side on the same partitions (files from
// `empc mpqp solve`). Per partition and split rule (the lattice rule once per lattice_max_laws):
// the tree's size as the blob stores it (split records, deduplicated hyperplanes and laws, the
// planned lattice tables, in float64 and float32), the static worst case of a step's location
// (levels, multiply-adds, comparisons), the build time, and a check of the located law against
// the partition's own at sampled points and at every region's Chebyshev centre, with the error
// measured as verify measures it: |u_tree - u| / max(1, |u|), inf-norms.
#include <Eigen/Dense>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "explicit/locate/tree.hpp"
#include "explicit/locate/tree_eval.hpp"
#include "explicit/synthetic/synthetic_partition.hpp"
#include "mpqp/partition_io.hpp"
#include "tools/cli/app.hpp"

namespace empc::cli {

namespace {

constexpr int kFirstMoves = 2;  // nu: the first move's rows of a partition's laws

struct TreeBenchOptions {
  std::vector<std::string> partitions;
  std::vector<std::string> rules{"regions", "laws"};
  std::vector<int> lattice_max_laws{8};  // one "lattice" row per entry
  int samples = 20000;
  expl::TreeOptions tree;  // split_rule set per row
  bool json = false;
};

struct TreeBenchRow {
  std::string partition, rule;
  int regions = 0, laws = 0, nodes = 0, splits = 0, hyperplanes = 0, blob_laws = 0;
  int depth = 0, slivers = 0, unresolved = 0;
  int lattice_leaves = 0, lattice_max_laws = 0, lattice_most_laws = 0, lattice_most_terms = 0;
  int lattice_rejected = 0;  // cells whose lattice the safeguard refused
  long worst_mults = 0;      // the static worst case with the leaf's laws (location_cost)
  std::size_t bytes64 = 0, bytes32 = 0;
  std::size_t bytes32_v2 = 0;  // float32 in blob version 2's records (16-byte splits)
  long mults = 0, comparisons = 0;
  double seconds = 0, max_error = 0;
  int wrong = 0, checked = 0;  // points with an error above verify's 1e-8
  nlohmann::json worst;        // where the largest error is: theta, its region, the leaf
};

// "lattice" is the law rule with lattice leaves.
expl::SplitRule parse_rule(const std::string& name) {
  if (name == "regions") return expl::SplitRule::Regions;
  if (name == "laws" || name == "lattice") return expl::SplitRule::Laws;
  throw InputError("--rules: expected 'regions', 'laws' or 'lattice', got '" + name + "'");
}

// verify's error of the tree at theta against the region's own first move.
double tree_error(const expl::ExplicitController& ctl, const mpqp::Region& region,
                  const Eigen::VectorXd& theta) {
  const Eigen::VectorXd u = (region.K * theta + region.k).head(kFirstMoves);
  const Eigen::VectorXd v = expl::evaluate(ctl, theta);
  return (v - u).lpNorm<Eigen::Infinity>() / std::max(1.0, u.lpNorm<Eigen::Infinity>());
}

// Samples of the box (uniform, fixed seed) and every region's centre.
void check_tree(const mpqp::Partition& part, const expl::ExplicitController& ctl, int samples,
                TreeBenchRow& row) {
  constexpr double kVerifyTol = 1e-8;  // verify's bound on the first move's error
  const auto note = [&](std::size_t region, const Eigen::VectorXd& theta) {
    const double e = tree_error(ctl, part.regions[region], theta);
    ++row.checked;
    if (e > kVerifyTol) ++row.wrong;
    if (!(e > row.max_error)) return;
    row.max_error = e;
    const expl::TreeLookup at = expl::locate(ctl, theta);
    std::vector<int> path;  // the nodes the descent passed
    for (int node = 0; node >= 0 && ctl.nodes[static_cast<std::size_t>(node)].left >= 0;) {
      path.push_back(node);
      const expl::TreeNode& t = ctl.nodes[static_cast<std::size_t>(node)];
      node = t.a.dot(theta) <= t.b ? t.left : t.right;
    }
    row.worst = {{"theta", std::vector<double>(theta.data(), theta.data() + theta.size())},
                 {"region", region},
                 {"leaf", at.leaf},
                 {"path", path},
                 {"law", at.law},
                 {"error", e}};
  };
  for (std::size_t i = 0; i < part.regions.size(); ++i)
    if (part.regions[i].center.size() == part.theta_lb.size()) note(i, part.regions[i].center);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int p = static_cast<int>(part.theta_lb.size());
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd theta(p);
    for (int j = 0; j < p; ++j)
      theta(j) = part.theta_lb(j) + unit(rng) * (part.theta_ub(j) - part.theta_lb(j));
    const int region = expl::find_region(part, theta);
    if (region >= 0) note(static_cast<std::size_t>(region), theta);
  }
}

TreeBenchRow bench_one(const std::string& file, const mpqp::Partition& part,
                       const std::string& rule, int lattice_max_laws, const TreeBenchOptions& o) {
  expl::TreeOptions to = o.tree;
  to.split_rule = parse_rule(rule);
  to.lattice_max_laws = lattice_max_laws;
  const auto t0 = std::chrono::steady_clock::now();
  const expl::TreeBuild built = expl::compile_explicit(part, kFirstMoves, {}, to);
  TreeBenchRow row;
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  row.partition = file;
  row.rule = lattice_max_laws > 0 ? rule + " " + std::to_string(lattice_max_laws) : rule;
  row.lattice_max_laws = lattice_max_laws;
  row.lattice_leaves = built.stats.lattice_leaves;
  row.lattice_most_laws = built.stats.lattice_most_laws;
  row.lattice_most_terms = built.stats.lattice_most_terms;
  row.lattice_rejected = built.stats.lattice_rejected;
  row.regions = built.stats.regions;
  row.laws = built.stats.unique_laws;
  row.nodes = built.stats.nodes;
  row.slivers = built.stats.slivers;
  row.unresolved = built.stats.unresolved_leaves;
  const int p = built.controller.p();
  // The blob's own sizes (controller_storage equals the writer's, tests/explicit).
  const expl::ControllerStorage b64 = expl::controller_storage(built.controller, 8);
  const expl::ControllerStorage b32 = expl::controller_storage(built.controller, 4);
  const expl::LocationCost cost = expl::location_cost(built.controller);
  row.splits = b64.splits;
  row.hyperplanes = b64.hyperplanes;
  row.blob_laws = b64.laws;
  row.depth = cost.levels;
  row.bytes64 = b64.bytes;
  row.bytes32 = b32.bytes;
  // Version 2 stored a split in 16 bytes and a controller record in 44 (docs/blob.md).
  constexpr std::size_t kV2ExtraPerSplit = 8, kV2ExtraPerController = 4;
  row.bytes32_v2 =
      b32.bytes + kV2ExtraPerSplit * static_cast<std::size_t>(b32.splits) + kV2ExtraPerController;
  // Worst case of one location: a dot product and a comparison per level, then the law (the
  // figures before lattices); worst_mults adds a lattice leaf's laws (location_cost).
  row.comparisons = cost.comparisons;
  row.mults = static_cast<long>(row.depth) * p + static_cast<long>(kFirstMoves) * p;
  row.worst_mults = cost.multiply_adds;
  check_tree(part, built.controller, o.samples, row);
  return row;
}

nlohmann::json row_json(const TreeBenchRow& r) {
  return {{"partition", r.partition},
          {"rule", r.rule},
          {"regions", r.regions},
          {"laws", r.laws},
          {"nodes", r.nodes},
          {"splits", r.splits},
          {"hyperplanes", r.hyperplanes},
          {"blob_laws", r.blob_laws},
          {"lattice_max_laws", r.lattice_max_laws},
          {"lattice_leaves", r.lattice_leaves},
          {"lattice_most_laws", r.lattice_most_laws},
          {"lattice_most_terms", r.lattice_most_terms},
          {"lattice_rejected", r.lattice_rejected},
          {"worst_multiply_adds", r.worst_mults},
          {"depth", r.depth},
          {"multiply_adds", r.mults},
          {"comparisons", r.comparisons},
          {"bytes_float64", r.bytes64},
          {"bytes_float32", r.bytes32},
          {"bytes_float32_v2", r.bytes32_v2},
          {"build_seconds", r.seconds},
          {"slivers", r.slivers},
          {"unresolved_leaves", r.unresolved},
          {"checked", r.checked},
          {"wrong", r.wrong},
          {"max_error", r.max_error},
          {"worst", r.worst}};
}

void print_table(std::ostream& os, const std::vector<TreeBenchRow>& rows) {
  os << "| partition | rule | regions | laws | splits | hyperplanes | laws stored | lattice leaves "
        "(most laws, terms) | bytes f64 | bytes f32 | f32 in v2 | levels | multiply-adds | "
        "multiply-adds with leaf | comparisons | build s | checked | max error |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const TreeBenchRow& r : rows) {
    char line[512];
    std::snprintf(line, sizeof line,
                  "| %s | %s | %d | %d | %d | %d | %d | %d (%d, %d) | %zu | %zu | %zu | %d | %ld | "
                  "%ld | %ld | "
                  "%.2f | %d | %.1e%s |\n",
                  r.partition.c_str(), r.rule.c_str(), r.regions, r.laws, r.splits, r.hyperplanes,
                  r.blob_laws, r.lattice_leaves, r.lattice_most_laws, r.lattice_most_terms,
                  r.bytes64, r.bytes32, r.bytes32_v2, r.depth, r.mults, r.worst_mults,
                  r.comparisons, r.seconds, r.checked, r.max_error, r.wrong > 0 ? " (WRONG)" : "");
    os << line;
  }
}

void run_tree_bench(const TreeBenchOptions& o) {
  Output out(o.json);
  std::vector<TreeBenchRow> rows;
  for (const std::string& file : o.partitions) {
    const mpqp::Partition part = mpqp::load_partition(file);
    const std::string name = std::filesystem::path(file).filename().string();
    for (const std::string& rule : o.rules) {
      if (rule != "lattice") {
        rows.push_back(bench_one(name, part, rule, 0, o));
        continue;
      }
      for (int n : o.lattice_max_laws) rows.push_back(bench_one(name, part, rule, n, o));
    }
  }
  print_table(out.text(), rows);
  nlohmann::json report = {{"rows", nlohmann::json::array()}};
  bool wrong = false;
  for (const TreeBenchRow& r : rows) {
    report["rows"].push_back(row_json(r));
    wrong = wrong || r.wrong > 0;
  }
  out.emit(report);
  if (wrong) throw Exit(kExitFailure, "bench tree: a tree located a wrong law (see the table)");
}

}  // namespace

void register_bench_tree(CLI::App& bench) {
  auto o = std::make_shared<TreeBenchOptions>();
  CLI::App* sub = bench.add_subcommand(
      "tree",
      "Point-location trees built by each split rule on the same partitions: blob bytes, static "
      "worst case (levels, multiply-adds, comparisons), build time, and a check of the laws");
  sub->add_option("partitions", o->partitions, "partition files (from empc mpqp solve)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--rules", o->rules,
                  "split rules: regions (the older), laws (ParametricDAQP's, the compiler's), "
                  "lattice (laws with lattice leaves)")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--lattice-max-laws", o->lattice_max_laws,
                  "the lattice rule's most laws per lattice leaf, e.g. 4,8,16 (a row each)")
      ->delimiter(',')
      ->check(CLI::Range(2, expl::kMaxLatticeLaws))
      ->capture_default_str();
  sub->add_option("--samples", o->samples, "sampled points per tree checked")
      ->check(CLI::Range(0, 10000000))
      ->capture_default_str();
  sub->add_option("--exact-candidates", o->tree.exact_candidates,
                  "most candidate planes per node scored exactly (TreeOptions)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--cut-weight", o->tree.cut_weight, "the regions rule's weight on cut regions")
      ->capture_default_str();
  sub->add_option("--sliver-radius", o->tree.sliver_radius,
                  "regions thinner than this are patched in after the tree (0: none)")
      ->capture_default_str();
  sub->add_option("--threads", o->tree.threads, "worker threads (default: all cores)");
  sub->add_flag("--json", o->json, "print a JSON report on stdout");
  sub->callback([o] { run_tree_bench(*o); });
}

}  // namespace empc::cli
