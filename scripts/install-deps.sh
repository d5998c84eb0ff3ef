#!/usr/bin/env bash
# Installs the Debian 12 packages empc builds, tests and plots with.
# Idempotent: when every package is already there it only checks and returns (about a second).
set -euo pipefail

packages=(
  build-essential cmake git pkg-config
  libeigen3-dev                       # dense linear algebra everywhere
  libcgal-dev libgmp-dev libmpfr-dev  # polytopes, exact LPs and QPs (mpqp/)
  libnlopt-cxx-dev                    # calibration, full-load curve, tuning
  libboost-dev                        # Boost.Odeint (engine), Boost headers
  nlohmann-json3-dev                  # every JSON file
  libcli11-dev                        # the empc command line
  libgtest-dev libgmock-dev libbenchmark-dev  # tests and benchmarks
  gnuplot-nox                         # PNG plots
  clang libclang-rt-14-dev clang-format  # libFuzzer, sanitizer runtimes, format check
  ninja-build                         # the build tool of scripts/build.sh and sanitize.sh
  valgrind                            # instruction counts of the runtime
  parallel slurm-wlm munge            # sharded compiles: GNU parallel, a single-node Slurm (CI)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
