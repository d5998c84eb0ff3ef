#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include "tests/support/run_command.hpp"

namespace {

using empc::test::CommandResult;

// Runs the real empc binary (path from CMake) and captures stdout and its exit code.
CommandResult run_empc(const std::string& args) {
  const std::string cmd = std::string(EMPC_BINARY) + " " + args + " 2>/dev/null";
  return empc::test::run_command(cmd);
}

}  // namespace

TEST(Cli, UnknownSubcommandOrOptionExitsWithUsageCode) {
  EXPECT_EQ(run_empc("frobnicate").code, 2);
  EXPECT_EQ(run_empc("--no-such-option").code, 2);
  EXPECT_EQ(run_empc("").code, 2);  // a subcommand is required
}

TEST(Cli, HelpListsEverySubcommandAndVersionPrints) {
  const CommandResult help = run_empc("--help");
  EXPECT_EQ(help.code, 0);
  for (const char* sub : {"mpqp", "engine", "grid", "compile", "link", "verify", "simulate",
                          "study", "verdict", "demo", "bench"})
    EXPECT_NE(help.out.find(sub), std::string::npos) << sub;
  const CommandResult version = run_empc("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.out.find("empc"), std::string::npos);
}
