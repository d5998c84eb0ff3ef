// Blob version 5's 18-bit leaf payloads: a controller with more than 16 384 laws and more than
// 16 384 lattice words (version 4's limits) is written, accepted by empc_init and evaluated at
// every leaf as the C++ reference evaluates it; and lattice records shared by several leaves
// (stored once) are accepted only where the leaves name a record's start, and only if every
// record is named.
#include <gtest/gtest.h>

#include "empc/blob_format.h"
#include "empc/crc32.h"
#include "explicit/locate/tree_eval.hpp"
#include "lattice_tables.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

using expl::BlobScalar;

constexpr int kDepth = 15;                    // 32 768 leaves: half law leaves, half lattice leaves
constexpr int kLeaves = 1 << kDepth;          // leaf i covers theta_0 in [i, i + 1] / kLeaves
constexpr double kFar = 1e6;                  // the lattice's constant bounds, never active
constexpr std::uint32_t kV4MaxLeaf = 0x3FFF;  // version 4's largest payload

// The blob with `at` set to `v` and its CRC made to match, so the structural checks must judge.
empc_status forged_init(std::vector<std::uint8_t> b, std::size_t at, std::uint32_t v) {
  set(b, at, v);
  set(b, EMPC_H_CRC32,
      empc_crc32(0, b.data() + EMPC_H_CRC_START, get(b, EMPC_H_TOTAL_SIZE) - EMPC_H_CRC_START));
  empc_ctrl c;
  return empc_init(&c, b.data(), b.size());
}

// Byte offset of controller `ctrl`'s field, and of its split `split`'s word 0.
std::size_t ctrl_field(const std::vector<std::uint8_t>& b, std::uint32_t ctrl, int field) {
  return get(b, EMPC_H_WORDS_OFFSET) +
         4u * (get(b, EMPC_H_CTRL_WORDS) + ctrl * EMPC_CTRL_WORDS + field);
}
std::size_t split_word0(const std::vector<std::uint8_t>& b, std::uint32_t ctrl,
                        std::uint32_t split) {
  return get(b, EMPC_H_WORDS_OFFSET) +
         4u * (get(b, EMPC_H_TREE_WORDS) +
               (get(b, ctrl_field(b, ctrl, EMPC_C_SPLIT_FIRST)) + split) * EMPC_TREE_WORDS);
}

// Leaves [lo, hi) of the wide controller below node `at`: splits on theta_0, leaf i a law leaf
// of its own constant law (i, -i) if even, else a lattice leaf max(-kFar, min(law i, kFar)) on
// output 0 and law i's row 1 on output 1, law i being (i, i + 0.5).
void build(expl::ExplicitController& c, int at, int lo, int hi) {
  if (hi - lo == 1) {
    expl::ExplicitLaw law = constant_law(EMPC_P_FB, lo);
    law.k[1] = lo % 2 == 0 ? -lo : lo + 0.5;
    c.laws.push_back(law);
    if (lo % 2 == 0) {
      c.nodes[at].law = static_cast<int>(c.laws.size()) - 1;
      return;
    }
    expl::LatticeLeaf l;
    l.laws = {static_cast<int>(c.laws.size()) - 1, 0, 1};  // law i, -kFar, kFar
    l.terms = {{0b010, 0b101}, {0b001}};
    c.lattices.push_back(l);
    c.nodes[at].lattice = static_cast<int>(c.lattices.size()) - 1;
    return;
  }
  const int mid = (lo + hi) / 2;
  c.nodes[at].a = Eigen::VectorXd::Unit(EMPC_P_FB, 0);
  c.nodes[at].b = static_cast<double>(mid) / kLeaves;
  c.nodes[at].left = static_cast<int>(c.nodes.size());
  c.nodes[at].right = static_cast<int>(c.nodes.size()) + 1;
  c.nodes.resize(c.nodes.size() + 2);
  const int left = c.nodes[at].left, right = c.nodes[at].right;
  build(c, left, lo, mid);
  build(c, right, mid, hi);
}

expl::ExplicitController wide_controller() {
  expl::ExplicitController c;
  c.theta_lb = Eigen::VectorXd::Zero(EMPC_P_FB);
  c.theta_ub = Eigen::VectorXd::Ones(EMPC_P_FB);
  c.laws = {constant_law(EMPC_P_FB, -kFar), constant_law(EMPC_P_FB, kFar)};
  c.nodes.resize(1);
  build(c, 0, 0, kLeaves);
  return c;
}

TEST(BlobPayloads, LawsAndLatticeWordsBeyondVersion4sLimitAreEvaluatedAtEveryLeaf) {
  const expl::ControllerTable table = table_with_fb(wide_controller());
  const std::vector<std::uint8_t> blob = expl::write_blob(table, BlobScalar::Float32);
  const empc_ctrl c = init_or_fail(blob);
  const std::uint32_t fb =
      get(blob, get(blob, EMPC_H_WORDS_OFFSET) +
                    4u * (get(blob, EMPC_H_NODE_WORDS) + EMPC_NODE_WORDS + EMPC_NW_FB));
  ASSERT_GT(get(blob, ctrl_field(blob, fb, EMPC_C_N_LAWS)), kV4MaxLeaf + 1);
  ASSERT_GT(get(blob, ctrl_field(blob, fb, EMPC_C_N_LAT_WORDS)), kV4MaxLeaf + 1);
  const expl::ExplicitController& ctl = table.nodes[1].fb[0];
  for (int i = 0; i < kLeaves; ++i) {
    Eigen::VectorXd theta = Eigen::VectorXd::Constant(EMPC_P_FB, 0.5);
    theta[0] = (i + 0.5) / kLeaves;
    double move[2];
    ASSERT_EQ(empc_eval_node(&c, 1, 0, 0, theta.data(), move, nullptr), EMPC_OK);
    // the leaf's own law: (i, -i) or (i, i + 0.5), exact in float32
    ASSERT_EQ(move[0], i) << i;
    ASSERT_EQ(move[1], i % 2 == 0 ? -i : i + 0.5) << i;
    if (i % 64 == 0) {
      const Eigen::VectorXd want = expl::evaluate(ctl, theta);
      ASSERT_EQ(move[0], want[0]) << i;
    }
  }
  // the last split's children: a law leaf and a lattice leaf, both with nonzero high bits; a
  // high bit more puts each beyond its table
  const std::uint32_t last = get(blob, ctrl_field(blob, fb, EMPC_C_N_SPLITS)) - 1;
  const std::size_t w0 = split_word0(blob, fb, last);
  const std::uint32_t high = get(blob, w0);
  ASSERT_NE(high >> EMPC_TREE_HIGH_SHIFT & 0xFu, 0u);
  ASSERT_NE(high >> (EMPC_TREE_HIGH_SHIFT + 4) & 0xFu, 0u);
  EXPECT_EQ(forged_init(blob, w0, high | 8u << EMPC_TREE_HIGH_SHIFT), EMPC_E_INDEX);
  EXPECT_EQ(forged_init(blob, w0, high | 8u << (EMPC_TREE_HIGH_SHIFT + 4)), EMPC_E_INDEX);
}

// saturating() with both root children lattice leaves: of the same lattice (one record, named
// twice), or of two (two records, in the order the breadth-first walk names them).
expl::ControllerTable twin_table(bool same) {
  expl::ControllerTable t = saturation_table();
  for (auto& g : t.nodes) {
    for (auto* set : {&g.fb, &g.ff}) {
      for (auto& c : *set) {
        expl::LatticeLeaf other;
        other.laws = {3, 1, 2};
        other.terms = {{0b001}, {0b010, 0b100}};
        c.lattices.push_back(other);
        c.nodes[1].law = -1;
        c.nodes[1].lattice = same ? 0 : 1;
      }
    }
  }
  return t;
}

TEST(BlobPayloads, SharedLatticeRecordsAreNamedAtTheirStartAndAllNamed) {
  expl::BlobStats st;
  const expl::ControllerTable table = twin_table(true);
  const std::vector<std::uint8_t> same = expl::write_blob(table, BlobScalar::Float64, &st);
  EXPECT_EQ(st.lattices, 8);  // one record per controller, named by both leaves
  ASSERT_EQ(get(same, ctrl_field(same, 0, EMPC_C_N_LAT_WORDS)), 5u);
  const empc_ctrl c = init_or_fail(same);
  const expl::ExplicitController& ctl = table.nodes[0].fb[0];
  const Eigen::VectorXd theta = 0.5 * (ctl.theta_lb + ctl.theta_ub);
  double move[2];
  ASSERT_EQ(empc_eval_node(&c, 0, 0, 0, theta.data(), move, nullptr), EMPC_OK);
  EXPECT_NEAR(move[0], expl::evaluate(ctl, theta)[0], 1e-12);
  const std::size_t codes = split_word0(same, 0, 0) + 4;
  const std::uint32_t lat = EMPC_TREE_LEAF | EMPC_TREE_LATTICE;
  ASSERT_EQ(get(same, codes), lat | lat << 16);
  for (std::uint32_t at = 1; at <= 5; ++at) {  // inside the record, or past the table's end
    EXPECT_EQ(forged_init(same, codes, lat | (lat | at) << 16), EMPC_E_INDEX) << at;
  }
  // the record-start bitmap (controller 0's record is the lattice table's first): a start
  // claimed inside the record, so that the second leaf's offset 2 would pass, is caught where
  // the record is checked
  const std::size_t bits = get(same, EMPC_H_WORDS_OFFSET) + 4u * get(same, EMPC_H_LAT_STARTS);
  ASSERT_EQ(get(same, bits) & 0x1Fu, 1u);
  EXPECT_EQ(forged_init(same, bits, get(same, bits) | 1u << 2), EMPC_E_LATTICE);
  const std::vector<std::uint8_t> two = expl::write_blob(twin_table(false), BlobScalar::Float64);
  ASSERT_EQ(get(two, ctrl_field(two, 0, EMPC_C_N_LAT_WORDS)), 10u);
  const std::size_t codes2 = split_word0(two, 0, 0) + 4;
  ASSERT_EQ(get(two, codes2), lat | (lat | 5u) << 16);
  EXPECT_EQ(forged_init(two, codes2, lat | lat << 16), EMPC_E_LATTICE);  // record 2 never named
  EXPECT_EQ(forged_init(two, codes2, (lat | 5u) | (lat | 5u) << 16), EMPC_E_INDEX);  // not next
}

}  // namespace
}  // namespace empc::test
