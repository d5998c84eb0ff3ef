#pragma once
// The empc command line. Each subcommand group lives in its own cmd_*.cpp and registers itself
// on the app through the functions below.
#include <CLI/CLI.hpp>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace empc::cli {

// Exit codes: 0 success, 1 failure of the work (bad input file, failed check), 2 bad usage.
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// Thrown by a command to end with a given exit code after printing `what()` (if not empty).
class Exit : public std::runtime_error {
 public:
  Exit(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// Where a command's report goes: with --json one JSON object on stdout and the human text on
// stderr; without, the human text on stdout.
class Output {
 public:
  explicit Output(bool json) : json_(json) {}
  bool json() const { return json_; }
  std::ostream& text() const;
  // Prints the JSON object (only with --json).
  void emit(const nlohmann::json& report) const;

 private:
  bool json_;
};

int run(int argc, char** argv);

// Registration, one per cmd_*.cpp.
void register_mpqp(CLI::App& app);
void register_engine(CLI::App& app);
void register_grid(CLI::App& app);
void register_compile(CLI::App& app);
void register_link(CLI::App& app);
void register_verify(CLI::App& app);
void register_simulate(CLI::App& app);
void register_study(CLI::App& app);
void register_verdict(CLI::App& app);
void register_limit_cycles(CLI::App& app);
void register_demo(CLI::App& app);
void register_bench(CLI::App& app);

// `empc bench <what>`: each owner registers its own benchmark on the bench subcommand.
void register_bench_mpqp(CLI::App& bench);
void register_bench_engine(CLI::App& bench);
void register_bench_runtime(CLI::App& bench);
void register_bench_tree(CLI::App& bench);

// For commands whose issue has not landed yet: they exist in --help and fail clearly.
void register_pending(CLI::App& parent, const std::string& name, const std::string& description,
                      int issue);

}  // namespace empc::cli
