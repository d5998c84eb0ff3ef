// empc_init rejects every damaged blob with the status that names the damage, and the writer
// refuses tables the runtime could not run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "common/error.hpp"
#include "empc/blob_format.h"
#include "empc/crc32.h"
#include "explicit/synthetic/synthetic_table.hpp"
#include "lattice_tables.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

using expl::BlobScalar;

std::vector<std::uint8_t> small_blob(BlobScalar s = BlobScalar::Float64) {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 2;
  spec.n_fuel = 2;
  spec.depth = 2;
  spec.laws = 2;
  return expl::write_blob(expl::synthetic_table(spec), s);
}

// Forged damage: the CRC is made to match again, so the structural checks must catch it.
void fix_crc(std::vector<std::uint8_t>& b) {
  set(b, EMPC_H_CRC32,
      empc_crc32(0, b.data() + EMPC_H_CRC_START, get(b, EMPC_H_TOTAL_SIZE) - EMPC_H_CRC_START));
}

empc_status init(const std::vector<std::uint8_t>& b, std::size_t len) {
  empc_ctrl c;
  const empc_status s = empc_init(&c, b.data(), len);
  if (s != EMPC_OK) {
    // a rejected controller refuses to step
    empc_inputs in{1.2, 0.3, 1000, 20, 1.2, 0.3, EMPC_MODE_FB};
    empc_outputs out;
    EXPECT_EQ(empc_step(&c, &in, &out), EMPC_E_NOT_INIT);
  }
  return s;
}
empc_status init(const std::vector<std::uint8_t>& b) {
  return init(b, b.size());
}

// Byte offset of word `index` of the word section, and of scalar `index`.
std::size_t word_at(const std::vector<std::uint8_t>& b, std::uint32_t index) {
  return get(b, EMPC_H_WORDS_OFFSET) + 4u * index;
}
std::size_t ctrl_field(const std::vector<std::uint8_t>& b, std::uint32_t ctrl, int field) {
  return word_at(b, get(b, EMPC_H_CTRL_WORDS) + ctrl * EMPC_CTRL_WORDS + field);
}

TEST(BlobRejects, ValidBlobIsAcceptedAlsoUnalignedAndPadded) {
  for (const BlobScalar s : {BlobScalar::Float64, BlobScalar::Float32}) {
    const std::vector<std::uint8_t> b = small_blob(s);
    EXPECT_EQ(init(b), EMPC_OK);
    std::vector<std::uint8_t> shifted(b.size() + 3 + 64, 0xA5);
    std::memcpy(shifted.data() + 3, b.data(), b.size());
    empc_ctrl c;
    // odd address and flash padding after total_size
    EXPECT_EQ(empc_init(&c, shifted.data() + 3, b.size() + 64), EMPC_OK);
  }
}

TEST(BlobRejects, EveryTruncation) {
  const std::vector<std::uint8_t> b = small_blob();
  for (std::size_t len = 0; len < b.size(); ++len) {
    EXPECT_EQ(init(b, len), EMPC_E_TRUNCATED) << len;
  }
}

TEST(BlobRejects, BitFlipsAtEveryBytePosition) {
  const std::vector<std::uint8_t> good = small_blob(BlobScalar::Float32);
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (const std::uint8_t mask : {0x01, 0x80}) {
      std::vector<std::uint8_t> b = good;
      b[i] ^= mask;
      const empc_status s = init(b);
      if (i < 4) {
        EXPECT_EQ(s, EMPC_E_MAGIC) << i;
      } else if (i < 8) {
        EXPECT_EQ(s, EMPC_E_VERSION) << i;
      } else if (i < 12) {  // total_size: beyond the buffer, or a shorter range the CRC misses
        EXPECT_TRUE(s == EMPC_E_TRUNCATED || s == EMPC_E_CRC) << i << " " << s;
      } else {
        EXPECT_EQ(s, EMPC_E_CRC) << i;
      }
    }
  }
}

TEST(BlobRejects, WrongMagicAndVersion) {
  std::vector<std::uint8_t> b = small_blob();
  b[0] = 'X';
  EXPECT_EQ(init(b), EMPC_E_MAGIC);
  b = small_blob();
  set(b, EMPC_H_VERSION, EMPC_BLOB_VERSION + 1);
  fix_crc(b);
  EXPECT_EQ(init(b), EMPC_E_VERSION);
  set(b, EMPC_H_VERSION, 0);
  EXPECT_EQ(init(b), EMPC_E_VERSION);
}

TEST(BlobRejects, ForgedHeaderValues) {
  const std::vector<std::uint8_t> good = small_blob();
  const auto forged = [&](std::size_t field, std::uint32_t value) {
    std::vector<std::uint8_t> b = good;
    set(b, field, value);
    fix_crc(b);
    return init(b);
  };
  EXPECT_EQ(forged(EMPC_H_SCALAR_TYPE, 3), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_HEADER_SIZE, 64), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_P_FB, 6), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_N_SPEED, 1), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_N_FUEL, 100000), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_RESERVED, 1), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_MAX_DEPTH, 1000), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_MAX_DEPTH, get(good, EMPC_H_MAX_DEPTH) + 1), EMPC_E_TREE);
  EXPECT_EQ(forged(EMPC_H_N_SCALARS, 0xFFFFFFFFu), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_WORDS_OFFSET, 8), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_SCALARS_OFFSET, get(good, EMPC_H_WORDS_OFFSET)), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_TREE_WORDS, get(good, EMPC_H_N_WORDS)), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_N_CTRL, 0x7FFFFFFFu), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_LIMITS, get(good, EMPC_H_N_SCALARS) - 4), EMPC_E_RANGE);
}

TEST(BlobRejects, ForgedIndicesAndTrees) {
  const std::vector<std::uint8_t> good = small_blob();
  const auto forged = [&](std::size_t at, std::uint32_t value) {
    std::vector<std::uint8_t> b = good;
    set(b, at, value);
    fix_crc(b);
    return init(b);
  };
  const std::uint32_t n_ctrl = get(good, EMPC_H_N_CTRL);
  const std::uint32_t node_words = get(good, EMPC_H_NODE_WORDS);
  // grid node 0: its FB slot out of range, then naming an FF controller
  EXPECT_EQ(forged(word_at(good, node_words + EMPC_NW_FB), n_ctrl), EMPC_E_INDEX);
  const std::uint32_t ff0 = get(good, word_at(good, node_words + EMPC_NW_FF));
  EXPECT_EQ(forged(word_at(good, node_words + EMPC_NW_FB + 1), ff0), EMPC_E_INDEX);
  EXPECT_EQ(forged(word_at(good, node_words + EMPC_NW_FLAGS), 6), EMPC_E_VALUE);
  // controller 0 (depth 2: splits 0..2, the root's children splits 1 and 2, theirs leaves).
  // A split record is its first split child's index (bits 0..23) with the children's high bits,
  // then the children's 16-bit codes: a hyperplane index, or EMPC_TREE_LEAF | a law index.
  const std::uint32_t n_hp = get(good, ctrl_field(good, 0, EMPC_C_N_HP));
  const std::uint32_t n_laws = get(good, ctrl_field(good, 0, EMPC_C_N_LAWS));
  const std::uint32_t root = get(good, ctrl_field(good, 0, EMPC_C_ROOT));
  ASSERT_LT(root, n_hp);  // a split, testing a hyperplane
  ASSERT_EQ(get(good, ctrl_field(good, 0, EMPC_C_N_SPLITS)), 3u);
  const std::size_t tree0 =
      word_at(good, get(good, EMPC_H_TREE_WORDS) +
                        get(good, ctrl_field(good, 0, EMPC_C_SPLIT_FIRST)) * EMPC_TREE_WORDS);
  const std::size_t split1 = tree0 + 4 * EMPC_TREE_WORDS;
  const std::uint32_t root_codes = get(good, tree0 + 4), leaf_codes = get(good, split1 + 4);
  ASSERT_EQ(get(good, tree0), 1u);  // root: its first split child is split 1 (then split 2)
  ASSERT_EQ(root_codes & EMPC_TREE_LEAF, 0u);
  ASSERT_EQ(get(good, split1), 0u);  // split 1: two leaves
  ASSERT_TRUE(leaf_codes & EMPC_TREE_LEAF);
  const auto codes = [](std::uint32_t left, std::uint32_t right) { return left | right << 16; };
  const std::uint32_t right_hp = root_codes >> 16, leaf = leaf_codes & 0xFFFFu;
  EXPECT_EQ(forged(tree0, 0), EMPC_E_TREE);   // the root is its own child: a cycle
  EXPECT_EQ(forged(tree0, 2), EMPC_E_TREE);   // split 1 skipped: not breadth-first
  EXPECT_EQ(forged(split1, 3), EMPC_E_TREE);  // two leaves naming a split child
  EXPECT_EQ(forged(tree0 + 4, codes(n_hp, right_hp)), EMPC_E_INDEX);  // left child's hyperplane
  EXPECT_EQ(forged(tree0 + 4, codes(0, n_hp)), EMPC_E_INDEX);  // the right child's hyperplane
  EXPECT_EQ(forged(split1 + 4, codes(EMPC_TREE_LEAF | n_laws, leaf)), EMPC_E_INDEX);
  EXPECT_EQ(forged(split1 + 4, codes(0, leaf)), EMPC_E_TREE);  // a leaf turned split: not stored
  EXPECT_EQ(forged(tree0 + 4, codes(0, EMPC_TREE_LEAF)), EMPC_E_TREE);  // split 2 never named
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_ROOT), n_hp), EMPC_E_INDEX);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_ROOT), EMPC_TREE_LEAF | 0), EMPC_E_TREE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_ROOT), 0x10000u | root), EMPC_E_TREE);  // high bits
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_ROOT), EMPC_TREE_MAX_ROOT + 1), EMPC_E_TREE);
  // version 5's high bits (word 0, 24..27 left, 28..31 right): on a leaf, a payload beyond the
  // laws; on a split child, not allowed at all; the child index is bits 0..23 only
  EXPECT_EQ(forged(split1, 1u << EMPC_TREE_HIGH_SHIFT), EMPC_E_INDEX);
  EXPECT_EQ(forged(split1, 8u << (EMPC_TREE_HIGH_SHIFT + 4)), EMPC_E_INDEX);
  EXPECT_EQ(forged(tree0, 1u | 1u << EMPC_TREE_HIGH_SHIFT), EMPC_E_TREE);
  EXPECT_EQ(forged(tree0, 1u | 1u << (EMPC_TREE_HIGH_SHIFT + 4)), EMPC_E_TREE);
  EXPECT_EQ(forged(tree0, 1u | 1u << 23), EMPC_E_TREE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_N_SPLITS), 2), EMPC_E_TREE);  // split 2 not stored
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_N_SPLITS), 4), EMPC_E_TREE);  // one never named
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_N_SPLITS), 0), EMPC_E_TREE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_DEPTH), 1), EMPC_E_TREE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_P), 5), EMPC_E_HEADER);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_LAW_FIRST), get(good, EMPC_H_N_SCALARS)),
            EMPC_E_RANGE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_SPLIT_FIRST), get(good, EMPC_H_N_TREE_NODES)),
            EMPC_E_RANGE);
}

// Every lattice field (version 4, and version 5's 18-bit offsets), forged one at a time on a blob
// whose controllers each hold one lattice record (saturation_lattice: 3 laws, masks 2 + 1, so 5
// words: the header, laws 1 | 2, law 3 | unused, masks 0b010 | 0b101, mask 0b001 | unused), the
// right child of each root.
TEST(BlobRejects, ForgedLatticeFields) {
  const std::vector<std::uint8_t> good = expl::write_blob(saturation_table(), BlobScalar::Float64);
  ASSERT_EQ(init(good), EMPC_OK);
  const auto forged = [&](std::size_t at, std::uint32_t value) {
    std::vector<std::uint8_t> b = good;
    set(b, at, value);
    fix_crc(b);
    return init(b);
  };
  const std::uint32_t n_lat = get(good, EMPC_H_N_LAT_WORDS);
  ASSERT_EQ(n_lat, 8u * 5u);
  ASSERT_EQ(get(good, EMPC_H_MAX_LAT_LAWS), 3u);
  ASSERT_EQ(get(good, EMPC_H_MAX_LAT_TERMS), 2u);
  // header: bounds beyond the runtime's limits, half zero, or not the records' own maximum
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_LAWS, EMPC_MAX_LATTICE_LAWS + 1), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_LAWS, 0), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_LAWS, 4), EMPC_E_LATTICE);
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_LAWS, 2), EMPC_E_LATTICE);
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_TERMS, EMPC_MAX_LATTICE_TERMS + 1), EMPC_E_HEADER);
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_TERMS, 3), EMPC_E_LATTICE);
  EXPECT_EQ(forged(EMPC_H_MAX_LAT_TERMS, 1), EMPC_E_LATTICE);
  // header: the lattice table outside the word section, or too short for the controllers'
  EXPECT_EQ(forged(EMPC_H_N_LAT_WORDS, n_lat + 1), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_N_LAT_WORDS, n_lat - 1), EMPC_E_RANGE);
  EXPECT_EQ(forged(EMPC_H_LAT_WORDS, get(good, EMPC_H_N_WORDS)), EMPC_E_RANGE);
  // the record-start bitmap (40 lattice words: 2 words, bits 40..63 unused): outside the word
  // section, an unused bit set, a record's start cleared, a start claimed inside a record
  const std::uint32_t starts = get(good, EMPC_H_LAT_STARTS);
  const std::size_t bits = word_at(good, starts);
  ASSERT_EQ(get(good, bits), 0x42108421u);  // records at 0, 5, ..., 30
  ASSERT_EQ(get(good, bits + 4), 1u << 3);  // and 35
  EXPECT_EQ(forged(EMPC_H_LAT_STARTS, get(good, EMPC_H_N_WORDS) - 1), EMPC_E_RANGE);
  EXPECT_EQ(forged(bits + 4, 1u << 3 | 1u << 8), EMPC_E_LATTICE);
  EXPECT_EQ(forged(bits, 0x42108421u & ~1u), EMPC_E_LATTICE);
  EXPECT_EQ(forged(bits, 0x42108421u | 1u << 2), EMPC_E_LATTICE);
  // controller 0's record: its table outside the lattice table, or cutting a record short (or
  // taking in a word of the next controller's, which no leaf names)
  const std::uint32_t lat_from = get(good, ctrl_field(good, 0, EMPC_C_LAT_FIRST));
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_LAT_FIRST), 0), EMPC_E_RANGE);  // its own record
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_LAT_FIRST), lat_from + n_lat), EMPC_E_RANGE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_LAT_FIRST), 0xFFFFFFFFu), EMPC_E_RANGE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_N_LAT_WORDS), 4), EMPC_E_RANGE);
  EXPECT_EQ(forged(ctrl_field(good, 0, EMPC_C_N_LAT_WORDS), 6), EMPC_E_LATTICE);  // unnamed
  // the lattice leaf's code (the root's right child): beyond the controller's table, or at a
  // word that is no valid record
  const std::size_t tree0 =
      word_at(good, get(good, EMPC_H_TREE_WORDS) +
                        get(good, ctrl_field(good, 0, EMPC_C_SPLIT_FIRST)) * EMPC_TREE_WORDS);
  const std::uint32_t codes = get(good, tree0 + 4);
  ASSERT_EQ(codes >> 16, EMPC_TREE_LEAF | EMPC_TREE_LATTICE | 0u);
  const std::uint32_t left = codes & 0xFFFFu;
  const auto lattice_code = [&](std::uint32_t offset) {
    return left | (EMPC_TREE_LEAF | EMPC_TREE_LATTICE | (offset & 0x3FFFu)) << 16;
  };
  EXPECT_EQ(forged(tree0 + 4, lattice_code(5)), EMPC_E_INDEX);
  EXPECT_EQ(forged(tree0 + 4, lattice_code(0x3FFF)), EMPC_E_INDEX);
  EXPECT_EQ(forged(tree0 + 4, lattice_code(1)), EMPC_E_INDEX);  // laws 1 | 2: not a record start
  // the offset's high bits (word 0's 28..31, the right child's): beyond the table
  ASSERT_EQ(get(good, tree0), 0u);
  EXPECT_EQ(forged(tree0, 1u << (EMPC_TREE_HIGH_SHIFT + 4)), EMPC_E_INDEX);
  EXPECT_EQ(forged(tree0, 0xFu << (EMPC_TREE_HIGH_SHIFT + 4)), EMPC_E_INDEX);
  // the record: its header's counts, law indices, masks and unused halves
  const std::size_t rec =
      word_at(good, get(good, EMPC_H_CTRL_WORDS) + lat_from);  // counted from controller 0's record
  const std::uint32_t head = get(good, rec);
  ASSERT_EQ(head, 3u | 2u << 8 | 1u << 16);
  ASSERT_EQ(get(good, rec + 4), 1u | 2u << 16);
  ASSERT_EQ(get(good, rec + 8), 3u);
  ASSERT_EQ(get(good, rec + 12), 0b010u | 0b101u << 16);
  ASSERT_EQ(get(good, rec + 16), 0b001u);
  EXPECT_EQ(forged(rec, head & ~0xFFu), EMPC_E_LATTICE);                   // no laws
  EXPECT_EQ(forged(rec, (head & ~0xFFu) | 17u), EMPC_E_LATTICE);           // above the header's 3
  EXPECT_EQ(forged(rec, head & ~0xFF00u), EMPC_E_LATTICE);                 // output 0 without masks
  EXPECT_EQ(forged(rec, head & ~0xFF0000u), EMPC_E_LATTICE);               // output 1 without masks
  EXPECT_EQ(forged(rec, (head & ~0xFF0000u) | 3u << 16), EMPC_E_LATTICE);  // above the header's 2
  EXPECT_EQ(forged(rec, head | 1u << 24), EMPC_E_LATTICE);                 // the unused byte
  const std::uint32_t n_laws = get(good, ctrl_field(good, 0, EMPC_C_N_LAWS));
  EXPECT_EQ(forged(rec + 4, n_laws | 2u << 16), EMPC_E_INDEX);          // law index out of range
  EXPECT_EQ(forged(rec + 8, 3u | 1u << 16), EMPC_E_LATTICE);            // unused law half
  EXPECT_EQ(forged(rec + 12, 0u | 0b101u << 16), EMPC_E_LATTICE);       // an empty mask
  EXPECT_EQ(forged(rec + 12, 0b010u | 0b1001u << 16), EMPC_E_LATTICE);  // a bit beyond 3 laws
  EXPECT_EQ(forged(rec + 16, 0b001u | 1u << 16), EMPC_E_LATTICE);       // unused mask half
  // a law leaf's code cannot reach a lattice: law indices stop at n_laws, high bits or not
  EXPECT_EQ(forged(tree0 + 4, (codes & 0xFFFF0000u) | EMPC_TREE_LEAF | 0x3FFFu), EMPC_E_INDEX);
  EXPECT_EQ(forged(tree0, 0xFu << EMPC_TREE_HIGH_SHIFT), EMPC_E_INDEX);
}

TEST(BlobRejects, ForgedNumbers) {
  const std::vector<std::uint8_t> good = small_blob(BlobScalar::Float32);
  const std::size_t scalars = get(good, EMPC_H_SCALARS_OFFSET);
  const auto forged = [&](std::uint32_t index, float value) {
    std::vector<std::uint8_t> b = good;
    std::uint32_t bits;
    std::memcpy(&bits, &value, 4);
    set(b, scalars + 4u * index, bits);
    fix_crc(b);
    return init(b);
  };
  const std::uint32_t last = get(good, EMPC_H_N_SCALARS) - 1;
  EXPECT_EQ(forged(last, std::nanf("")), EMPC_E_VALUE);
  EXPECT_EQ(forged(last, INFINITY), EMPC_E_VALUE);
  const std::uint32_t speed = get(good, EMPC_H_SPEED_AXIS);
  EXPECT_EQ(forged(speed, 1e6f), EMPC_E_VALUE);  // axis no longer increasing
  const std::uint32_t limits = get(good, EMPC_H_LIMITS);
  EXPECT_EQ(forged(limits, 200.0f), EMPC_E_VALUE);      // u_min > u_max
  EXPECT_EQ(forged(limits + 4, -0.02f), EMPC_E_VALUE);  // dt <= 0
  const std::uint32_t box = get(good, ctrl_field(good, 0, EMPC_C_BOX));
  EXPECT_EQ(forged(box, 1e9f), EMPC_E_VALUE);  // theta_lb > theta_ub
}

TEST(BlobRejects, NullArguments) {
  const std::vector<std::uint8_t> b = small_blob();
  empc_ctrl c;
  EXPECT_EQ(empc_init(nullptr, b.data(), b.size()), EMPC_E_NULL);
  EXPECT_EQ(empc_init(&c, nullptr, b.size()), EMPC_E_NULL);
  empc_ctrl zero{};
  empc_inputs in{};
  empc_outputs out;
  EXPECT_EQ(empc_step(&zero, &in, &out), EMPC_E_NOT_INIT);
  ASSERT_EQ(empc_init(&c, b.data(), b.size()), EMPC_OK);
  EXPECT_EQ(empc_step(&c, nullptr, &out), EMPC_E_NULL);
  EXPECT_EQ(empc_step(&c, &in, nullptr), EMPC_E_NULL);
  in.mode = 3;
  EXPECT_EQ(empc_step(&c, &in, &out), EMPC_E_MODE);
}

TEST(BlobWriterRejects, TablesTheRuntimeCouldNotRun) {
  expl::SyntheticTableSpec spec;
  spec.depth = 2;
  const expl::ExplicitController base = expl::synthetic_table(spec).nodes[0].fb[0];
  const auto rejects = [&](const expl::ExplicitController& c, const std::string& needle) {
    try {
      expl::write_blob(table_with_fb(c), BlobScalar::Float64);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("node (0, 1) fb variant 0"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  expl::ExplicitController c = base;
  c.nodes[c.nodes[0].left].left = 0;  // a cycle back to the root
  c.nodes[c.nodes[0].left].right = 0;
  c.nodes[c.nodes[0].left].a = c.nodes[0].a;
  rejects(c, "without cycles");
  c = base;
  c.nodes[0].right = 99;
  rejects(c, "child indices in [0, 7)");
  c = base;
  c.nodes[0].right = -1;
  rejects(c, "both children or none");
  c = base;
  c.nodes.back().law = 9;
  rejects(c, "a law index");
  c = base;
  c.nodes[0].a.resize(4);
  rejects(c, "dimension 8");
  c = base;
  c.laws[0].K(0, 0) = NAN;
  c.laws[1].K(0, 0) = NAN;
  rejects(c, "a finite number");
  c = base;
  c.theta_lb[3] = c.theta_ub[3] + 1;
  rejects(c, "theta_lb <= theta_ub");
  // float32 overflow is caught too
  expl::ControllerTable t = table_with_fb(base);
  t.nodes[2].u_ss[0] = 1e300;
  EXPECT_NO_THROW(expl::write_blob(t, BlobScalar::Float64));
  EXPECT_THROW(expl::write_blob(t, BlobScalar::Float32), InputError);
}

TEST(BlobWriterRejects, LatticesTheRuntimeCouldNotRun) {
  expl::SyntheticTableSpec spec;
  spec.depth = 1;
  const expl::ExplicitController base = saturating(expl::synthetic_table(spec).nodes[0].fb[0]);
  const auto rejects = [&](const expl::ExplicitController& c, const std::string& needle) {
    try {
      expl::write_blob(table_with_fb(c), BlobScalar::Float32);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("node (0, 1) fb variant 0"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  EXPECT_NO_THROW(expl::write_blob(table_with_fb(base), BlobScalar::Float32));
  expl::ExplicitController c = base;
  c.nodes[2].lattice = 1;
  rejects(c, "or a lattice index in [0, 1)");
  c = base;
  c.nodes[2].law = 0;  // a leaf naming both
  rejects(c, "not both");
  c = base;
  c.lattices[0].laws.assign(EMPC_MAX_LATTICE_LAWS + 1, 0);
  rejects(c, "lattice 0: expected 1 to 16 laws, got 17");
  c = base;
  c.lattices[0].laws[1] = 4;
  rejects(c, "lattice 0: expected law indices in [0, 4), got 4");
  c = base;
  c.lattices[0].terms.pop_back();
  rejects(c, "masks for 2 outputs, got 1");
  c = base;
  c.lattices[0].terms[1].clear();
  rejects(c, "lattice 0 output 1: expected 1 to 64 masks, got 0");
  c = base;
  c.lattices[0].terms[0].assign(EMPC_MAX_LATTICE_TERMS + 1, 1);
  rejects(c, "1 to 64 masks, got 65");
  c = base;
  c.lattices[0].terms[0][0] = 0;
  rejects(c, "masks that are nonzero and name only its 3 laws, got 0");
  c = base;
  c.lattices[0].terms[1][0] = 0b1000;
  rejects(c, "lattice 0 output 1: expected masks that are nonzero and name only its 3 laws, got 8");
}

TEST(BlobWriter, DeduplicatesAndReportsSizes) {
  expl::SyntheticTableSpec spec;
  spec.depth = 6;
  spec.reuse_hyperplane = 0.5;
  expl::ControllerTable t = expl::synthetic_table(spec);
  t.nodes[3].fb[0] = t.nodes[0].fb[0];  // an identical controller is stored once
  expl::BlobStats st;
  const std::vector<std::uint8_t> b = expl::write_blob(t, BlobScalar::Float32, &st);
  EXPECT_EQ(st.bytes, b.size());
  EXPECT_EQ(st.controllers, 11);
  EXPECT_EQ(st.controllers_shared, 1);
  EXPECT_GT(st.hyperplanes_deduped, 0);
  EXPECT_EQ(st.tree_nodes, 11 * 127);
  EXPECT_EQ(st.splits, 11 * 63);
  EXPECT_EQ(st.hyperplanes + st.hyperplanes_deduped, 11 * 63);
  EXPECT_LE(st.laws, 11 * spec.laws);
  EXPECT_EQ(st.max_depth, 6);
  EXPECT_EQ(st.split_bytes, 8u);
  EXPECT_EQ(st.law_fb_bytes, 72u);
  EXPECT_EQ(st.hyperplane_fb_bytes, 36u);
  EXPECT_EQ(init(b), EMPC_OK);
}

}  // namespace
}  // namespace empc::test
