// Lattice leaves in blob version 4: a saturation u = clamp(K theta + k, lo, hi) as a lattice leaf
// next to a law leaf, written in float64 and float32, read by empc_init and evaluated by the
// runtime as the C++ reference (explicit/locate/tree_eval.cpp) evaluates it; so are leaves of 2 to
// 16 laws with random masks (every case of the runtime's mask kernel); a non-finite law value
// at a lattice leaf holds the command; a blob without lattice leaves keeps version 3's layout with
// the new fields zero.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "empc/blob_format.h"
#include "explicit/locate/tree_eval.hpp"
#include "lattice_tables.hpp"
#include "rounded_table.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

using expl::BlobScalar;

constexpr double kSameMove = 1e-12;  // the same products summed in another order

std::uint32_t word(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(b[at + i]) << (8 * i);
  return v;
}

TEST(LatticeLeaves, SaturationMatchesTheReferenceInFloat64AndFloat32) {
  const expl::ControllerTable table = saturation_table();
  for (const BlobScalar s : {BlobScalar::Float64, BlobScalar::Float32}) {
    const expl::ControllerTable ref = s == BlobScalar::Float32 ? rounded_to_float(table) : table;
    expl::BlobStats st;
    const std::vector<std::uint8_t> blob = expl::write_blob(table, s, &st);
    EXPECT_EQ(st.max_lattice_laws, 3);
    EXPECT_EQ(st.max_lattice_terms, 2);
    EXPECT_EQ(st.lattices, 8);  // one per controller: 4 nodes x (FB, FF)
    const empc_ctrl c = init_or_fail(blob);
    std::mt19937_64 rng(3);
    int low = 0, high = 0, inside = 0;
    for (std::size_t node = 0; node < ref.nodes.size(); ++node) {
      for (const std::uint32_t kind : {0u, 1u}) {
        const expl::ExplicitController& ctl =
            kind == 0 ? ref.nodes[node].fb[0] : ref.nodes[node].ff[0];
        const int p = ctl.p();
        for (int k = 0; k < 500; ++k) {
          // the box and 10 % beyond it, so clamping is exercised too
          Eigen::VectorXd theta(p);
          for (int m = 0; m < p; ++m) {
            const double w = ctl.theta_ub[m] - ctl.theta_lb[m];
            theta[m] = std::uniform_real_distribution<double>(ctl.theta_lb[m] - 0.1 * w,
                                                              ctl.theta_ub[m] + 0.1 * w)(rng);
          }
          double move[2];
          ASSERT_EQ(empc_eval_node(&c, static_cast<std::uint32_t>(node), kind, 0, theta.data(),
                                   move, nullptr),
                    EMPC_OK);
          const Eigen::VectorXd want = expl::evaluate(ctl, theta);
          EXPECT_NEAR(move[0], want[0], kSameMove * (1 + std::abs(want[0])));
          EXPECT_NEAR(move[1], want[1], kSameMove * (1 + std::abs(want[1])));
          // at the lattice leaf, output 0 is the law clamped onto [lo, hi]: all three cases met
          const Eigen::VectorXd t = theta.cwiseMax(ctl.theta_lb).cwiseMin(ctl.theta_ub);
          if (expl::locate(ctl, theta).lattice == 0) {
            const double v = ctl.laws[0].K.row(0).dot(t) + ctl.laws[0].k[0];
            const double lo = ctl.laws[1].k[0], hi = ctl.laws[2].k[0];  // as the blob rounds them
            EXPECT_NEAR(move[0], std::clamp(v, lo, hi), kSameMove * (1 + std::abs(v)));
            (v < lo ? low : v > hi ? high : inside) += 1;
          }
        }
      }
    }
    EXPECT_GT(low, 20);
    EXPECT_GT(high, 20);
    EXPECT_GT(inside, 20);
  }
}

// A tree that is one lattice leaf: the root's code names the record.
TEST(LatticeLeaves, RootThatIsALatticeLeaf) {
  const expl::ControllerTable table = saturation_table(true);
  const std::vector<std::uint8_t> blob = expl::write_blob(table, BlobScalar::Float64);
  EXPECT_EQ(word(blob, EMPC_H_N_TREE_NODES), 0u);
  const empc_ctrl c = init_or_fail(blob);
  const expl::ExplicitController& ctl = table.nodes[2].fb[0];
  const Eigen::VectorXd theta = 0.5 * (ctl.theta_lb + ctl.theta_ub);
  double move[2];
  ASSERT_EQ(empc_eval_node(&c, 2, 0, 0, theta.data(), move, nullptr), EMPC_OK);
  const Eigen::VectorXd want = expl::evaluate(ctl, theta);
  EXPECT_NEAR(move[0], want[0], kSameMove);
  EXPECT_NEAR(move[1], want[1], kSameMove);
}

// A law of a lattice leaf that overflows to NaN is dropped by min and max; the runtime carries it
// into the move instead, so the step holds the command (EMPC_F_NUMERIC) rather than move on the
// other laws' value. A NaN input holds it as well, before any lattice is read.
TEST(LatticeLeaves, NonFiniteLawValueHoldsTheCommand) {
  expl::ControllerTable table = saturation_table(true);
  for (auto& g : table.nodes) {
    for (auto& c : g.fb) {
      for (int m = 0; m < EMPC_P_FB; ++m) c.laws[2].K.col(m).setConstant(m % 2 ? -1e308 : 1e308);
    }
  }
  const std::vector<std::uint8_t> blob = expl::write_blob(table, BlobScalar::Float64);
  empc_ctrl c = init_or_fail(blob);
  empc_reset_to(&c, 40.0, 55.0);
  const empc_inputs in{1.3, 0.25, 1200, 60, 1.3, 0.25, EMPC_MODE_FB};
  empc_outputs out;
  ASSERT_EQ(empc_step(&c, &in, &out), EMPC_OK);
  EXPECT_TRUE(out.flags & EMPC_F_NUMERIC) << out.flags;
  EXPECT_EQ(out.u_egr, 40.0);
  EXPECT_EQ(out.u_vgt, 55.0);
  EXPECT_EQ(out.laws, 4u * 3u);  // every corner's lattice evaluated its three laws
  empc_inputs bad = in;
  bad.x_egr = NAN;
  ASSERT_EQ(empc_step(&c, &bad, &out), EMPC_OK);
  EXPECT_EQ(out.flags, EMPC_F_BAD_INPUT);
  EXPECT_EQ(out.laws, 0u);
  EXPECT_EQ(out.u_egr, 40.0);
}

// Lattice leaves of 2 to 16 laws (1 to 8 pairs of the runtime's mask kernel, odd counts with a
// padded last pair) and random masks, as whole trees: the runtime's max-min is the reference's at
// random points, in float64 (the laws' values differ only by the order of a dot product's sums).
expl::ExplicitController random_lattice(const expl::ExplicitController& base, int n,
                                        std::mt19937_64& rng) {
  expl::ExplicitController c;
  c.theta_lb = base.theta_lb;
  c.theta_ub = base.theta_ub;
  const int p = base.p();
  std::uniform_real_distribution<double> coef(-1.0, 1.0);
  expl::LatticeLeaf leaf;
  for (int i = 0; i < n; ++i) {
    expl::ExplicitLaw l;
    l.K = Eigen::MatrixXd::NullaryExpr(2, p, [&] { return coef(rng); });
    l.k = Eigen::Vector2d(coef(rng), coef(rng));
    c.laws.push_back(l);
    leaf.laws.push_back(i);
  }
  std::uniform_int_distribution<int> mask(1, (1 << n) - 1), count(1, 6);
  leaf.terms.resize(2);
  for (auto& t : leaf.terms) {
    const int terms = count(rng);
    for (int k = 0; k < terms; ++k) t.push_back(static_cast<std::uint16_t>(mask(rng)));
  }
  c.lattices = {leaf};
  c.nodes.resize(1);
  c.nodes[0].lattice = 0;
  return c;
}

TEST(LatticeLeaves, WideLatticesMatchTheReference) {
  std::mt19937_64 rng(11);
  for (const int n : {2, 3, 8, 9, 15, 16}) {
    expl::ControllerTable table = saturation_table(true);
    for (auto& g : table.nodes) {
      for (auto* set : {&g.fb, &g.ff}) {
        for (auto& c : *set) c = random_lattice(c, n, rng);
      }
    }
    const std::vector<std::uint8_t> blob = expl::write_blob(table, BlobScalar::Float64);
    ASSERT_EQ(word(blob, EMPC_H_MAX_LAT_LAWS), static_cast<std::uint32_t>(n));
    const empc_ctrl c = init_or_fail(blob);
    for (std::size_t node = 0; node < table.nodes.size(); ++node) {
      for (const std::uint32_t kind : {0u, 1u}) {
        const expl::ExplicitController& ctl =
            kind == 0 ? table.nodes[node].fb[0] : table.nodes[node].ff[0];
        for (int k = 0; k < 200; ++k) {
          Eigen::VectorXd theta(ctl.p());
          for (int m = 0; m < ctl.p(); ++m)
            theta[m] =
                std::uniform_real_distribution<double>(ctl.theta_lb[m], ctl.theta_ub[m])(rng);
          double move[2];
          ASSERT_EQ(empc_eval_node(&c, static_cast<std::uint32_t>(node), kind, 0, theta.data(),
                                   move, nullptr),
                    EMPC_OK);
          const Eigen::VectorXd want = expl::evaluate(ctl, theta);
          EXPECT_NEAR(move[0], want[0], kSameMove * (1 + std::abs(want[0]))) << n;
          EXPECT_NEAR(move[1], want[1], kSameMove * (1 + std::abs(want[1]))) << n;
        }
      }
    }
  }
}

// Without lattice leaves a blob (version 4 or 5) is version 3's layout with the new fields zero
// (and 12-word controller records): header words 104..119 and record words 10, 11.
TEST(LatticeLeaves, BlobWithoutLatticesHasZeroLatticeFields) {
  expl::SyntheticTableSpec spec;
  spec.depth = 3;
  expl::BlobStats st;
  const std::vector<std::uint8_t> b =
      expl::write_blob(expl::synthetic_table(spec), BlobScalar::Float32, &st);
  EXPECT_EQ(word(b, EMPC_H_VERSION), EMPC_BLOB_VERSION);
  for (std::uint32_t f = EMPC_H_N_LAT_WORDS; f < EMPC_BLOB_HEADER_SIZE; f += 4)
    EXPECT_EQ(word(b, f), 0u) << f;
  const std::size_t words = word(b, EMPC_H_WORDS_OFFSET);
  for (std::uint32_t k = 0; k < word(b, EMPC_H_N_CTRL); ++k) {
    const std::size_t rec = words + 4u * (word(b, EMPC_H_CTRL_WORDS) + k * EMPC_CTRL_WORDS);
    EXPECT_EQ(word(b, rec + 4u * EMPC_C_LAT_FIRST), 0u);
    EXPECT_EQ(word(b, rec + 4u * EMPC_C_N_LAT_WORDS), 0u);
  }
  EXPECT_EQ(st.lattices, 0);
  EXPECT_EQ(st.lattice_words, 0);
  empc_ctrl c = init_or_fail(b);
  empc_info info;
  ASSERT_EQ(empc_get_info(&c, &info), EMPC_OK);
  EXPECT_EQ(info.max_lattice_laws, 0u);
  EXPECT_EQ(info.max_lattice_terms, 0u);
}

}  // namespace
}  // namespace empc::test
