#pragma once
// The real grid (built once per build through the binary, shared with the sim tests) and blobs
// made from it without solving the whole grid's mpQPs: every controller the unconstrained law
// of its MPC (one leaf), except the nodes the caller compiles for real.
#include <filesystem>
#include <string>
#include <vector>

#include "../tools/sim_test_support.hpp"
#include "common/atomic_file.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/locate/tree.hpp"
#include "mpqp/solver.hpp"
#include "tools/cli/compile_options.hpp"
#include "tools/sim/online_grid.hpp"

namespace empc::test {

// The shipped design (tools/cli/compile_options.hpp), as `empc compile` builds it.
inline const expl::FormulationOptions& shipped_formulation() {
  static const expl::FormulationOptions f =
      cli::compile_options(cli::CompileSettings{}).formulation;
  return f;
}

inline const sim::OnlineGrid& real_online_grid() {
  static const sim::OnlineGrid g =
      sim::build_online_grid(sim::test::real_grid(), shipped_formulation());
  return g;
}

// The explicit controller of one MPC, solved as an mpQP and located by a tree (the compiler's
// steps for one controller), with the skeleton's box.
inline expl::ExplicitController compiled_controller(const expl::ExplicitController& box,
                                                    expl::MpcKind kind, const expl::PointModel& m) {
  const expl::CondensedMpc mpc = expl::build_mpqp(kind, m, m.design);
  const mpqp::Partition part = mpqp::solve_mpqp(mpc.problem);
  expl::ExplicitController c = expl::compile_explicit(part, 2).controller;
  c.theta_lb = box.theta_lb;
  c.theta_ub = box.theta_ub;
  return c;
}

// A feasible node near the middle of the grid with a single tuning variant.
inline int middle_node_with_one_variant(const sim::OnlineGrid& g) {
  const grids::Grid& grid = sim::test::real_grid();
  const int nf = static_cast<int>(grid.fuel_mg.size());
  int best = -1;
  double best_d = 1e9;
  for (int n = 0; n < static_cast<int>(grid.points.size()); ++n) {
    const grids::GridPoint& p = grid.points[static_cast<std::size_t>(n)];
    if (!p.feasible || g.models[static_cast<std::size_t>(n)].size() != 1) continue;
    const double d = std::abs(n / nf - 4) + std::abs(n % nf - 5);
    if (d < best_d) best_d = d, best = n;
  }
  return best;
}

// The blob file of the real grid with unconstrained laws everywhere and its manifest (the
// shipped design), written once per test process.
inline const std::string& unconstrained_blob_file() {
  static const std::string path = [] {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("empc_test_runtime_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string blob = (dir / "unconstrained.blob").string();
    const auto bytes = expl::write_blob(sim::test::unconstrained_table(real_online_grid()),
                                        expl::BlobScalar::Float32);
    write_file_atomic(blob, {reinterpret_cast<const char*>(bytes.data()), bytes.size()});
    write_file_atomic(
        cli::manifest_path(blob),
        nlohmann::json{{"design", cli::compile_settings_json(cli::CompileSettings{})}}.dump() +
            "\n");
    return blob;
  }();
  return path;
}

}  // namespace empc::test
