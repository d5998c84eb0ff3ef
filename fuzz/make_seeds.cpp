// Writes the fuzzer's seed corpus: a few tiny valid blobs from the blob writer (both scalar
// types, one and two tuning variants, trees of depth 0 to 3, lattice leaves), two with step
// inputs appended, and a few mutations of them (truncated, a flipped byte, a forged index, a
// forged high bit of a leaf payload with the CRC made to match).
// Run by fuzz/run.sh --seeds.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "empc/blob_format.h"
#include "empc/crc32.h"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/synthetic/synthetic_table.hpp"

namespace {

void save(const std::filesystem::path& dir, const std::string& name,
          const std::vector<std::uint8_t>& b) {
  empc::write_file_atomic(dir / name, {reinterpret_cast<const char*>(b.data()), b.size()});
  std::printf("%s: %zu bytes\n", name.c_str(), b.size());
}

std::uint32_t get(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(b[at + i]) << (8 * i);
  return v;
}

void set(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// `b` with the last split record's word 0 given a high bit of its right child's payload (blob
// version 5) and the CRC made to match, so the fuzzer starts at empc_init's payload checks.
std::vector<std::uint8_t> forged_high_bit(std::vector<std::uint8_t> b) {
  const std::uint32_t last = get(b, EMPC_H_N_TREE_NODES) - 1;
  const std::size_t w0 =
      get(b, EMPC_H_WORDS_OFFSET) + 4u * (get(b, EMPC_H_TREE_WORDS) + last * EMPC_TREE_WORDS);
  set(b, w0, get(b, w0) | 1u << (EMPC_TREE_HIGH_SHIFT + 4u));
  set(b, EMPC_H_CRC32,
      empc_crc32(0, b.data() + EMPC_H_CRC_START, get(b, EMPC_H_TOTAL_SIZE) - EMPC_H_CRC_START));
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds CORPUS_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  using empc::expl::BlobScalar;
  std::vector<std::uint8_t> first;
  for (int depth = 0; depth <= 3; ++depth) {
    empc::expl::SyntheticTableSpec spec;
    spec.n_speed = 2;
    spec.n_fuel = 2;
    spec.depth = depth;
    spec.laws = 2;
    spec.two_variants = depth % 2 == 1;
    spec.seed = 100 + static_cast<unsigned>(depth);
    const auto t = empc::expl::synthetic_table(spec);
    const auto b32 = empc::expl::write_blob(t, BlobScalar::Float32);
    save(dir, "valid_f32_depth" + std::to_string(depth) + ".blob", b32);
    save(dir, "valid_f64_depth" + std::to_string(depth) + ".blob",
         empc::expl::write_blob(t, BlobScalar::Float64));
    if (depth == 1) first = b32;
  }
  // lattice leaves (blob version 4): every other leaf a lattice of 3 laws with up to 3 masks per
  // output, in both scalar types; the lattice table and its record-start bitmap end the word
  // section
  std::vector<std::uint8_t> lattice;
  {
    empc::expl::SyntheticTableSpec spec;
    spec.n_speed = 2;
    spec.n_fuel = 2;
    spec.depth = 2;
    spec.laws = 4;
    spec.lattice_laws = 3;
    spec.seed = 110;
    const auto t = empc::expl::synthetic_table(spec);
    lattice = empc::expl::write_blob(t, BlobScalar::Float32);
    save(dir, "valid_f32_lattice.blob", lattice);
    save(dir, "valid_f64_lattice.blob", empc::expl::write_blob(t, BlobScalar::Float64));
  }
  // step inputs after the blob: 6 doubles and a mode byte per step
  std::vector<std::uint8_t> with_steps = first;
  const double steps[2][6] = {{1.3, 0.2, 900, 10, 1.4, 0.2}, {1.35, 0.22, 950, 12, 1.4, 0.2}};
  for (int k = 0; k < 2; ++k) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(steps[k]);
    with_steps.insert(with_steps.end(), p, p + sizeof steps[k]);
    with_steps.push_back(2);
  }
  save(dir, "valid_f32_with_steps.blob", with_steps);
  std::vector<std::uint8_t> lattice_steps = lattice;
  lattice_steps.insert(lattice_steps.end(), with_steps.begin() + static_cast<long>(first.size()),
                       with_steps.end());
  save(dir, "valid_f32_lattice_with_steps.blob", lattice_steps);
  std::vector<std::uint8_t> m(first.begin(), first.begin() + first.size() / 2);
  save(dir, "mut_truncated.blob", m);
  m = first;
  m[m.size() / 3] ^= 0x40;
  save(dir, "mut_flipped.blob", m);
  m = first;
  m[m.size() - 8] = 0xFF;  // a tree word made huge
  save(dir, "mut_tree_word.blob", m);
  m = lattice;
  // the last lattice record's last mask word (the record-start bitmap follows the records)
  m[get(m, EMPC_H_WORDS_OFFSET) +
    4u * (get(m, EMPC_H_LAT_WORDS) + get(m, EMPC_H_N_LAT_WORDS) - 1u) + 2u] ^= 0x01;
  save(dir, "mut_lattice_word.blob", m);
  save(dir, "mut_high_bit.blob", forged_high_bit(lattice));
  return 0;
}
