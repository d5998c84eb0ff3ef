#include "tools/cli/app.hpp"

#include <iostream>

#include "common/error.hpp"

namespace empc::cli {

std::ostream& Output::text() const {
  return json_ ? std::cerr : std::cout;
}

void Output::emit(const nlohmann::json& report) const {
  if (json_) std::cout << report.dump(1) << std::endl;
}

void register_pending(CLI::App& parent, const std::string& name, const std::string& description,
                      int issue) {
  CLI::App* sub = parent.add_subcommand(name, description);
  sub->allow_extras();
  sub->callback([name, issue] {
    throw Exit(kExitFailure, "empc " + name +
                                 ": this build does not have it yet (it arrives with issue #" +
                                 std::to_string(issue) + ")");
  });
}

int run(int argc, char** argv) {
  CLI::App app{
      "empc: an explicit MPC compiler for diesel engine air-path control (EGR valve and VGT).\n"
      "Offline it solves each operating point's MPC as a multiparametric QP and compiles the\n"
      "partitions into a controller blob; the C runtime evaluates it on the ECU.",
      "empc"};
  app.set_version_flag("--version", std::string("empc ") + EMPC_VERSION);
  app.require_subcommand(1);
  app.fallthrough(false);

  register_mpqp(app);
  register_engine(app);
  register_grid(app);
  register_compile(app);
  register_link(app);
  register_verify(app);
  register_simulate(app);
  register_study(app);
  register_verdict(app);
  register_limit_cycles(app);
  register_demo(app);
  register_bench(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "empc: " << e.what() << "\n(run 'empc --help' for the commands and options)\n";
    return kExitUsage;
  } catch (const Exit& e) {
    if (*e.what()) std::cerr << e.what() << "\n";
    return e.code();
  } catch (const InputError& e) {
    std::cerr << "empc: error: " << e.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "empc: error: " << e.what() << "\n";
    return kExitFailure;
  }
  return 0;
}

}  // namespace empc::cli
