// empc_step_with: the step's rules with the corners' first moves from outside. With the blob's own
// law as the outside law (empc_eval_node, the blob's descent one controller at a time) it is
// empc_step to the bit; a law that fails leaves the outputs and the state as they were; the law
// is asked about the cell's four corners with their weights and clamped theta.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>

#include "explicit/synthetic/synthetic_table.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

expl::ControllerTable table() {
  expl::SyntheticTableSpec spec;
  spec.n_speed = 3;
  spec.n_fuel = 4;
  spec.depth = 5;
  spec.two_variants = true;
  spec.seed = 9;
  return expl::synthetic_table(spec);
}

// The law empc_step applies, asked from outside: each corner's controller in the blob, located
// and evaluated by empc_eval_node. It records what it was asked.
struct BlobLaw {
  const empc_ctrl* c = nullptr;
  int calls = 0, fail_at = -1;  // the call that reports a failure (-1: none)
  double weight_sum[2] = {0, 0};
  bool theta_in_box = true;
};

int blob_law(void* ctx, std::uint32_t kind, const empc_corner corner[4], double move[4][2],
             std::uint32_t[4]) {
  BlobLaw& law = *static_cast<BlobLaw*>(ctx);
  if (law.calls++ == law.fail_at) return 1;
  law.weight_sum[kind] = 0;
  for (int n = 0; n < 4; ++n) {
    law.weight_sum[kind] += corner[n].weight;
    int clamped = 0;
    if (empc_eval_node(law.c, corner[n].node, kind, corner[n].variant, corner[n].theta, move[n],
                       &clamped) != EMPC_OK)
      return 1;
    if (clamped) law.theta_in_box = false;  // the step clamps before it asks
  }
  return 0;
}

TEST(StepWith, TheBlobsOwnLawGivesEmpcStepToTheBit) {
  const expl::ControllerTable t = table();
  for (const expl::BlobScalar scalar : {expl::BlobScalar::Float64, expl::BlobScalar::Float32}) {
    const std::vector<std::uint8_t> blob = expl::write_blob(t, scalar);
    empc_ctrl ecu = init_or_fail(blob), off = init_or_fail(blob);
    BlobLaw law;
    law.c = &off;
    InputWalk walk(t, 31);
    std::uint32_t flags_seen = 0;
    for (int k = 0; k < 3000; ++k) {
      const empc_inputs in = to_c(walk.next());
      empc_outputs a, b;
      ASSERT_EQ(empc_step(&ecu, &in, &a), EMPC_OK);
      ASSERT_EQ(empc_step_with(&off, &in, &b, blob_law, &law), EMPC_OK);
      // bit for bit: the same rules, and the same descent behind the law
      ASSERT_EQ(std::memcmp(&a.u_egr, &b.u_egr, sizeof a.u_egr), 0) << k;
      ASSERT_EQ(std::memcmp(&a.u_vgt, &b.u_vgt, sizeof a.u_vgt), 0) << k;
      ASSERT_EQ(std::memcmp(a.u_ff, b.u_ff, sizeof a.u_ff), 0) << k;
      ASSERT_EQ(std::memcmp(a.du0, b.du0, sizeof a.du0), 0) << k;
      ASSERT_EQ(a.flags, b.flags) << k;
      EXPECT_NEAR(law.weight_sum[0], 1.0, 1e-12) << k;
      flags_seen |= a.flags;
    }
    EXPECT_TRUE(law.theta_in_box);
    // the walk went where the rules differ, so they were compared there
    EXPECT_TRUE(flags_seen & EMPC_F_THETA_FB_CLAMPED);
    EXPECT_TRUE(flags_seen & EMPC_F_RHO_CLAMPED);
    EXPECT_TRUE(flags_seen & EMPC_F_VARIANT1);
  }
}

TEST(StepWith, AFailingLawLeavesTheOutputsAndTheStateAlone) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob), never_failed = init_or_fail(blob);
  BlobLaw law;
  law.c = &c;
  InputWalk walk(t, 32, /*switch_modes=*/false);  // FF MPC mode: two laws asked per step
  for (int k = 0; k < 400; ++k) {
    const empc_inputs in = to_c(walk.next());
    const bool fail = k % 37 == 5;
    // the FF law is asked first in FF MPC mode: fail it, or the FB law after it
    law.fail_at = fail ? law.calls + (k % 2) : -1;
    empc_state before, after;
    ASSERT_EQ(empc_get_state(&c, &before), EMPC_OK);
    empc_outputs out;
    std::memset(&out, 0xA5, sizeof out);
    const empc_outputs untouched = out;
    const empc_status s = empc_step_with(&c, &in, &out, blob_law, &law);
    if (fail) {
      ASSERT_EQ(s, EMPC_E_LAW) << k;
      ASSERT_EQ(std::memcmp(&out, &untouched, sizeof out), 0) << k;
      ASSERT_EQ(empc_get_state(&c, &after), EMPC_OK);
      ASSERT_EQ(std::memcmp(&before, &after, sizeof before), 0) << k;
      continue;
    }
    ASSERT_EQ(s, EMPC_OK) << k;
    empc_outputs want;
    ASSERT_EQ(empc_step(&never_failed, &in, &want), EMPC_OK);
    ASSERT_EQ(out.u_egr, want.u_egr) << k;
    ASSERT_EQ(out.u_vgt, want.u_vgt) << k;
  }
  EXPECT_EQ(empc_step_with(&c, nullptr, nullptr, blob_law, &law), EMPC_E_NULL);
  const empc_inputs in = to_c(walk.next());
  empc_outputs out;
  EXPECT_EQ(empc_step_with(&c, &in, &out, nullptr, &law), EMPC_E_NULL);
}

// The C++ side: what a law throws reaches the caller, and the controller is as it was.
class ThrowingLaws : public expl::CornerLaws {
 public:
  void moves(expl::MpcKind, const expl::Corners&, expl::CornerMoves&,
             expl::CornerLevels&) override {
    throw std::runtime_error("no law here");
  }
};

TEST(StepWith, AThrownLawIsRethrownWithTheStateUntouched) {
  const expl::ControllerTable t = table();
  const std::vector<std::uint8_t> blob = expl::write_blob(t, expl::BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  empc_reset_to(&c, 12.0, 34.0);
  const empc_ctrl before = c;
  ThrowingLaws laws;
  InputWalk walk(t, 33);
  const empc_inputs in = to_c(walk.next());
  empc_outputs out;
  EXPECT_THROW(expl::step_with_laws(c, in, out, laws), std::runtime_error);
  EXPECT_EQ(std::memcmp(&c, &before, sizeof c), 0);
}

}  // namespace
}  // namespace empc::test
