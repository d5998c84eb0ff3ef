#pragma once
// Shared by the simulation tests: the real grid of the shipped engine (built once per test
// process through the binary, as a user does), and a controller table whose every controller is
// the unconstrained critical region of its MPC (one leaf: the law -H^-1 (f + F theta)), i.e. the
// explicit solution wherever no constraint is active.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "explicit/formulate/online_mpc.hpp"
#include "grids/grid.hpp"
#include "tests/support/run_command.hpp"
#include "tools/sim/online_grid.hpp"

namespace empc::sim::test {

using empc::test::CommandResult;

inline CommandResult run_empc(const std::string& args, bool with_stderr = false) {
  const std::string cmd =
      std::string(EMPC_BINARY) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  return empc::test::run_command(cmd);
}

// The real grid, built once for every test process of this build: the file name carries the
// modification times of the empc binary and of the shipped inputs, so a rebuild or an edited
// config builds it again. `grid build` writes atomically, so parallel tests never see half a file.
// $EMPC_TEST_GRID names a grid file made beforehand instead: scripts/sanitize.sh passes the one the
// Release binary builds in seconds, which the unoptimised sanitizer binary needs minutes for (the
// grid build's own code is tested under the sanitizers on small grids, tests/grids/).
inline const std::filesystem::path& real_grid_file() {
  static const std::filesystem::path path = [] {
    namespace fs = std::filesystem;
    if (const char* given = std::getenv("EMPC_TEST_GRID"); given && *given) {
      if (!fs::exists(given))
        throw std::runtime_error(std::string("EMPC_TEST_GRID: no file ") + given);
      return fs::path(given);
    }
    const auto stamp = [](const fs::path& f) {
      return std::to_string(fs::last_write_time(f).time_since_epoch().count());
    };
    const fs::path src = EMPC_SOURCE_DIR;
    const std::string key = stamp(EMPC_BINARY) + "_" + stamp(src / "data/config/grid.json") + "_" +
                            stamp(src / "data/engine/wahlstrom_eriksson_2011.json");
    const auto p =
        fs::temp_directory_path() /
        ("empc_test_sim_grid_" + std::to_string(std::hash<std::string>{}(key)) + ".json");
    if (fs::exists(p)) return p;
    const CommandResult r = run_empc("grid build --quiet -o '" + p.string() + "'");
    if (r.code != 0) throw std::runtime_error("empc grid build failed for the sim tests");
    return p;
  }();
  return path;
}

inline const grids::Grid& real_grid() {
  static const grids::Grid g = grids::load_grid(real_grid_file());
  return g;
}

// The unconstrained law of an MPC: z = -H^-1 (f + F theta), first move only.
inline expl::ExplicitController unconstrained_controller(const expl::ExplicitController& box,
                                                         expl::MpcKind kind,
                                                         const expl::PointModel& m) {
  const expl::OnlineMpc mpc(kind, m, m.design);
  const mpqp::Problem& P = mpc.condensed().problem;
  const Eigen::LLT<Eigen::MatrixXd> llt(P.H);
  expl::ExplicitController c = box;
  expl::ExplicitLaw law;
  law.K = -llt.solve(P.F).topRows(2);
  law.k = -llt.solve(P.f).head(2);
  c.laws = {law};
  expl::TreeNode leaf;
  leaf.law = 0;
  c.nodes = {leaf};
  return c;
}

inline expl::ControllerTable unconstrained_table(const OnlineGrid& g) {
  expl::ControllerTable t = g.skeleton;
  for (std::size_t n = 0; n < t.nodes.size(); ++n)
    for (std::size_t s = 0; s < t.nodes[n].fb.size(); ++s) {
      t.nodes[n].fb[s] =
          unconstrained_controller(t.nodes[n].fb[s], expl::MpcKind::Fb, g.models[n][s]);
      t.nodes[n].ff[s] =
          unconstrained_controller(t.nodes[n].ff[s], expl::MpcKind::Ff, g.models[n][s]);
    }
  return t;
}

}  // namespace empc::sim::test
