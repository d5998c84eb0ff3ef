#include "tools/cli/bench_runtime_callgrind.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "tools/cli/app.hpp"

// The marked step: callgrind is told to count inside this function only and to dump after each
// call. extern "C" and noinline so its name is stable and every call is a real call.
extern "C" __attribute__((noinline)) empc_status empc_bench_measured_step(empc_ctrl* c,
                                                                          const empc_inputs* in,
                                                                          empc_outputs* out) {
  return empc_step(c, in, out);
}

namespace empc::cli::benchrt {

namespace fs = std::filesystem;

bool valgrind_available() {
  return std::system("valgrind --version >/dev/null 2>&1") == 0;
}

void replay_measured(const std::vector<std::uint8_t>& blob, const std::string& sequence_file,
                     const std::string& measure_file) {
  const InputSequence seq = load_sequence(sequence_file);
  std::vector<long> measured;
  std::istringstream in(read_file(measure_file));
  for (long k; in >> k;) measured.push_back(k);
  empc_ctrl c;
  if (empc_init(&c, blob.data(), blob.size()) != EMPC_OK)
    throw InputError("bench runtime child: the blob was rejected");
  start_replay(c, seq);
  empc_outputs out;
  std::size_t next = 0;
  for (std::size_t k = 0; k < seq.steps.size(); ++k) {
    if (next < measured.size() && measured[next] == static_cast<long>(k)) {
      empc_bench_measured_step(&c, &seq.steps[k], &out);
      ++next;
    } else {
      empc_step(&c, &seq.steps[k], &out);
    }
  }
}

StepInstructions callgrind_steps(const std::string& blob_path, const InputSequence& seq,
                                 std::vector<long> measured) {
  std::sort(measured.begin(), measured.end());
  measured.erase(std::unique(measured.begin(), measured.end()), measured.end());
  const fs::path dir = fs::temp_directory_path() / ("empc_callgrind_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path seq_file = dir / "sequence.bin", idx_file = dir / "measured.txt",
                 out = dir / "cg.out";
  save_sequence(seq_file, seq);
  std::string idx;
  for (long k : measured) idx += std::to_string(k) + "\n";
  write_file_atomic(idx_file, idx);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string cmd =
      "valgrind --tool=callgrind --collect-atstart=no --toggle-collect=empc_bench_measured_step"
      " --dump-after=empc_bench_measured_step --callgrind-out-file='" +
      out.string() + "' '" + self + "' bench runtime '" + blob_path + "' --replay '" +
      seq_file.string() + "' --measure '" + idx_file.string() + "' >'" + (dir / "log").string() +
      "' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    const std::string log = fs::exists(dir / "log") ? read_file(dir / "log") : "";
    fs::remove_all(dir);
    throw Exit(kExitFailure, "valgrind --tool=callgrind failed: " + cmd + "\n" + log);
  }
  StepInstructions r;
  for (std::size_t n = 0; n < measured.size(); ++n) {
    std::ifstream f(out.string() + "." + std::to_string(n + 1));
    std::string line;
    double total = -1;
    while (std::getline(f, line))
      if (line.rfind("totals:", 0) == 0 || line.rfind("summary:", 0) == 0)
        total = std::stod(line.substr(line.find(':') + 1));
    if (total < 0) {
      fs::remove_all(dir);
      throw Exit(kExitFailure, "callgrind wrote no count for measured step " +
                                   std::to_string(measured[n]) + " (dump " + std::to_string(n + 1) +
                                   " in " + dir.string() + ")");
    }
    r.index.push_back(measured[n]);
    r.instructions.push_back(total);
  }
  fs::remove_all(dir);
  return r;
}

}  // namespace empc::cli::benchrt
