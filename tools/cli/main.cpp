#include "tools/cli/app.hpp"

int main(int argc, char** argv) {
  return empc::cli::run(argc, argv);
}
