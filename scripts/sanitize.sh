#!/usr/bin/env bash
# Builds everything with clang under AddressSanitizer + UndefinedBehaviorSanitizer and runs every
# test of the runtime, the blob, its reader and writers, every parser and input check and the CLI.
# Usage: scripts/sanitize.sh [BUILD_DIR=build-asan]
#
# -O0 -gline-tables-only: under the sanitizers clang -O0 compiles the heaviest translation unit in
# 15 s of CPU against 41 s at -O1 (gcc -O1: 65 s), and compiling is most of this stage. -DNDEBUG
# keeps Eigen's and CGAL's internal assertions off, as in the Release build the tests are written
# for. The line tables are enough for the sanitizers' stack traces.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-asan}
flags="-O0 -gline-tables-only -DNDEBUG"
generator=()
[ -f "$dir/CMakeCache.txt" ] || generator=(-G Ninja)
CC=clang CXX=clang++ cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_C_FLAGS_DEBUG="$flags" -DCMAKE_CXX_FLAGS_DEBUG="$flags" \
  -DEMPC_SANITIZE=ON -DEMPC_BENCHMARKS=OFF -DCGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE=TRUE >/dev/null
cmake --build "$dir" -j"$(nproc)"

# The tests that drive the real grid take it from the Release binary when there is one (.ci/run
# builds it first): the unoptimised sanitizer binary needs minutes for it (tests/tools/sim_test_support.hpp).
release_empc=${EMPC_RELEASE_BINARY:-build/tools/empc}
if [ -x "$release_empc" ]; then
  "$release_empc" grid build --quiet -o "$dir/real_grid.json"
  export EMPC_TEST_GRID="$PWD/$dir/real_grid.json"
fi

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Left to the Release stage (scripts/test.sh): the numeric kernels' larger problems (dense and
# exact QPs, the mpQP solver and its partition checks, tree building and reduction, formulations,
# identification, the engine model's calibration and simulation, whole-grid compiles and studies).
# Unoptimised they take minutes each (QpDense.LargerProblemsMatchExact 222 s, CheckIndex 100-180 s),
# and their memory behaviour is the same code the tests kept here run on smaller inputs. Every test
# that reads a file, rejects an input, writes or reads a blob, or runs the runtime stays in.
# CompileGrid.BadPointIsNamed and GridBuild.FileRoundTripKeepsEveryValue (input check, grid file)
# stay; the cache test (CompileGrid.CacheGives...) solves its small grid three times, 100 s of CPU here.
heavy='^(QpDense|QpWarm|QpMpc|QpExact|CheckIndex|CheckContinuity|Solver|SolverBruteForce|DependentRows|RegionLocator|ShippedGrid/RealProblem|BoxIndex|TreeBuild|TreeReduce|TreeReal|TreeMerge|TreeLp|TreeFigures|CompileStudy|SimStudy|SimLoop|SimTuning|LeanBlockedMpc|DenseQpWorkspace|Calibration|Identification|GainPrior|StaticGain|EnginePlant|EngineSteadyState|FullLoad|Excitation|Dare|MoveBlocking|FbFormulation|FfFormulation)\.'
heavy+='|^CompileGrid\.(BlobEquals|CacheGives|VerifyCatches|VerifyFinds)|^GridBuild\.(Identif|Infeasible)'
# The sliver tests (LeftOut) build trees with exact LPs on three real problems: numeric kernels too.
heavy+='|^LeftOut\.'
# The sharded compile's end-to-end tests solve their grids two or three times (the one-shot compile
# and the shards); link's input checks (CompileShardCli.LinkNames...) stay.
heavy+='|^CompileShard\.|^CompileShardCli\.TwoShards'
# The generated air-path mpQPs are solved and checked whole (0.5-6 s each optimised), their exact
# centres too; `bench tree` builds trees with both split rules: numeric kernels again.
heavy+='|^(Seeds|Data)/RandomAirpath|^SolverExactCentres\.|^BenchTree\.'
# Lattice leaves are built with an LP per region, law and output; the overlap proof solves the
# generated air-path problems and checks them whole: numeric kernels (the lattice leaf's
# evaluation, its blob records and the runtime's reading of them stay, in TreeLatticeEval,
# LatticeLeaves and BlobRejects).
heavy+='|^TreeLatticeBuild\.|^OverlapProof\.'
ctest --test-dir "$dir" --output-on-failure -j"$(nproc)" -E "$heavy"
