#!/usr/bin/env bash
# Builds the libFuzzer target on empc_init + empc_step with clang (-fsanitize=fuzzer,address,
# undefined) and runs it for a bounded time on the corpus kept in fuzz/corpus/.
# Usage: fuzz/run.sh [SECONDS=60] [BUILD_DIR=build-fuzz]
#        fuzz/run.sh --seeds   (rewrites the seed blobs with the blob writer)
# New inputs the fuzzer finds go to BUILD_DIR/corpus, not into the repository; crashes are written
# to BUILD_DIR/ and make the script fail.
set -euo pipefail
cd "$(dirname "$0")/.."
CC=${CC:-clang}
CXX=${CXX:-clang++}

if [[ "${1:-}" == "--seeds" ]]; then
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
  "$CC" -std=c99 -O1 -Iruntime/include -c runtime/src/crc32.c -o "$out/crc32.o"
  "$CXX" -std=c++20 -O1 -I. -Iruntime/include -isystem /usr/include/eigen3 \
    fuzz/make_seeds.cpp explicit/blob/blob_writer.cpp explicit/synthetic/synthetic_table.cpp \
    common/atomic_file.cpp "$out/crc32.o" -o "$out/make_seeds"
  "$out/make_seeds" fuzz/corpus
  exit 0
fi

seconds=${1:-60}
dir=${2:-build-fuzz}
mkdir -p "$dir/corpus"
"$CC" -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -Iruntime/include runtime/src/*.c fuzz/fuzz_runtime.c -o "$dir/fuzz_runtime"
"$dir/fuzz_runtime" -max_total_time="$seconds" -max_len=65536 -timeout=10 \
  -artifact_prefix="$dir/" "$dir/corpus" fuzz/corpus
