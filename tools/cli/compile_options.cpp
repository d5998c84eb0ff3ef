#include "tools/cli/compile_options.hpp"

#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/json_read.hpp"

namespace empc::cli {

void add_compile_settings(CLI::App& c, CompileSettings& s) {
  c.add_option("--horizon", s.horizon, "prediction horizon N, steps of 20 ms")
      ->capture_default_str();
  c.add_option("--blocks", s.blocks, "move-block lengths, e.g. 1,2,4 (inputs held after the last)")
      ->delimiter(',')
      ->capture_default_str();
  c.add_option("--steps", s.steps, "prediction steps with the state limits, e.g. 1,2,5,10,25,50")
      ->delimiter(',')
      ->capture_default_str();
  c.add_option("--theta-margin", s.envelope_margin,
               "widening of the grid's steady-state envelope for Theta (fraction of its span)")
      ->capture_default_str();
  c.add_option("--time-limit", s.time_limit_s, "seconds per mpQP before it is cut short (0: none)")
      ->capture_default_str();
  c.add_option("--min-radius", s.min_radius,
               "regions thinner than this (Chebyshev radius in the unit box, theta scaled to "
               "[-1, 1]; the units verify reports) are left out of the tree and reported with "
               "the tree's error inside them")
      ->capture_default_str();
  c.add_option("--threads", s.threads, "worker threads (default: all cores)");
  c.add_flag("--merge", s.merge, "merge same-law neighbouring regions into convex unions");
  c.add_option("--lattice-max-laws", s.lattice_max_laws,
               "tree cells of 2 to N first-move laws become lattice (max-min) leaves, 0: none "
               "(at most " +
                   std::to_string(expl::kMaxLatticeLaws) + ")")
      ->capture_default_str();
}

expl::CompileOptions compile_options(const CompileSettings& s) {
  const auto bad = [](const std::string& opt, const std::string& what) {
    return InputError("option " + opt + ": expected " + what);
  };
  if (s.horizon < 1 || s.horizon > 500) throw bad("--horizon", "an integer in 1..500");
  if (s.blocks.empty()) throw bad("--blocks", "at least one block length");
  for (int b : s.blocks)
    if (b < 1) throw bad("--blocks", "block lengths >= 1");
  if (std::accumulate(s.blocks.begin(), s.blocks.end(), 0) > s.horizon)
    throw bad("--blocks",
              "block lengths summing to at most the horizon " + std::to_string(s.horizon));
  for (std::size_t i = 0; i < s.steps.size(); ++i)
    if (s.steps[i] < 1 || s.steps[i] > s.horizon || (i && s.steps[i] <= s.steps[i - 1]))
      throw bad("--steps", "strictly increasing steps within 1.." + std::to_string(s.horizon));
  if (!(s.envelope_margin >= 0 && s.envelope_margin <= 5)) throw bad("--theta-margin", "0..5");
  if (!(s.time_limit_s >= 0)) throw bad("--time-limit", "seconds >= 0");
  if (!(s.min_radius >= 0 && s.min_radius < 0.1)) throw bad("--min-radius", "0 <= r < 0.1");
  if (s.lattice_max_laws < 0 || s.lattice_max_laws > expl::kMaxLatticeLaws)
    throw bad("--lattice-max-laws", "0.." + std::to_string(expl::kMaxLatticeLaws));
  expl::CompileOptions o;
  o.formulation.design.N = s.horizon;
  o.formulation.design.blocking.lengths = s.blocks;
  o.formulation.design.constrained_steps = s.steps;
  o.formulation.envelope_margin = s.envelope_margin;
  o.time_limit_s = s.time_limit_s;
  o.min_radius = s.min_radius;
  o.threads = s.threads;
  o.reduce.merge = s.merge;
  o.tree.lattice_max_laws = s.lattice_max_laws;
  return o;
}

nlohmann::json compile_settings_json(const CompileSettings& s) {
  nlohmann::json j = {{"horizon", s.horizon},
                      {"blocks", s.blocks},
                      {"steps", s.steps},
                      {"theta_margin", s.envelope_margin},
                      {"time_limit_s", s.time_limit_s},
                      {"min_radius", s.min_radius},
                      {"merge", s.merge}};
  j["lattice_max_laws"] = s.lattice_max_laws;
  return j;
}

CompileSettings compile_settings_from_json(const nlohmann::json& j, const std::string& source) {
  const JsonReader r(j, source);
  CompileSettings s;
  const auto ints = [&](const std::string& key) {
    const Eigen::VectorXd v = r.vector(key);
    std::vector<int> out;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (v(i) != std::floor(v(i)))
        throw InputError(source + ": key '" + key + "': expected integers");
      out.push_back(static_cast<int>(v(i)));
    }
    return out;
  };
  s.horizon = static_cast<int>(r.number("horizon"));
  s.blocks = ints("blocks");
  s.steps = ints("steps");
  s.envelope_margin = r.number("theta_margin");
  s.time_limit_s = r.number("time_limit_s");
  s.merge = j.value("merge", false);
  if (j.contains("min_radius")) s.min_radius = r.number("min_radius");
  // A manifest without the key is of a tree from before lattice leaves.
  s.lattice_max_laws = j.contains("lattice_max_laws") ? r.integer("lattice_max_laws") : 0;
  compile_options(s);  // the same checks as the command line
  return s;
}

std::string manifest_path(const std::string& blob) {
  return blob + ".json";
}

nlohmann::json read_manifest(const std::string& blob) {
  const std::string manifest = manifest_path(blob);
  if (!std::filesystem::exists(manifest))
    throw InputError(manifest +
                     ": expected the compile's manifest next to the blob (written by "
                     "`empc compile`); it names the design the blob was built with");
  nlohmann::json m = nlohmann::json::parse(read_file(manifest), nullptr, false);
  if (m.is_discarded() || !m.is_object() || !m.contains("design"))
    throw InputError(manifest + ": key 'design': expected the compile's manifest (JSON)");
  return m;
}

expl::FormulationOptions blob_formulation(const std::string& blob) {
  const nlohmann::json m = read_manifest(blob);
  return compile_options(compile_settings_from_json(m["design"], manifest_path(blob) + " design"))
      .formulation;
}

}  // namespace empc::cli
