#pragma once
// Runs a shell command from a test (the real empc binary, GNU parallel, ...) and captures its
// standard output and exit status: the one popen loop the CLI tests share.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace empc::test {

struct CommandResult {
  int code;         // exit status, -1 when the command did not exit normally
  std::string out;  // what it printed on stdout (stderr too, if the command redirects it)
};

inline CommandResult run_command(const std::string& command) {
  FILE* p = popen(command.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace empc::test
