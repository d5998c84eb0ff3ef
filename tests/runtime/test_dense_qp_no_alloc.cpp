// Baseline (b) of `empc bench runtime` is only honest if the QP it times does the QP's work and
// not the heap's: after its first solve, a warm-started DenseQp solve through a kept workspace
// (and LeanBlockedMpc, which forms theta, g and b around it) must not allocate, and must give the
// same answer as the allocating path. The C runtime's step must not allocate either (issue 7).
//
// Allocations are counted by interposing glibc's malloc family in this executable (every
// operator new, std::vector and Eigen allocation ends there) and forwarding to glibc's own
// allocator. The sanitizers bring their own malloc, so under them the tests are skipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <vector>

#include "../mpqp/qp_mpc_like.hpp"
#include "empc/empc.h"
#include "explicit/formulate/online_mpc.hpp"
#include "mpqp/qp_dense.hpp"
#include "real_grid_blob.hpp"
#include "tools/cli/bench_runtime_lean_qp.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || \
    __has_feature(thread_sanitizer)
#define EMPC_OWN_MALLOC 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define EMPC_OWN_MALLOC 1
#endif
#if defined(__GLIBC__) && !defined(EMPC_OWN_MALLOC)
#define EMPC_COUNT_MALLOC 1
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
[[maybe_unused]] void note_allocation() {  // unused where the sanitizers own malloc
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#ifdef EMPC_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  note_allocation();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  note_allocation();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  note_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  note_allocation();
  void* q = __libc_memalign(a, n);
  if (!q) return ENOMEM;
  *p = q;
  return 0;
}
}
#endif

namespace {

using namespace empc;

// Allocations made by f().
template <class F>
long allocations_in(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

#ifdef EMPC_COUNT_MALLOC
#define SKIP_WITHOUT_COUNTER() (void)0
#else
#define SKIP_WITHOUT_COUNTER() GTEST_SKIP() << "the sanitizers own malloc: allocations not counted"
#endif

// The counter sees what it has to: operator new, std::vector and Eigen's dynamic storage.
TEST(AllocationCounter, SeesNewVectorsAndEigen) {
  SKIP_WITHOUT_COUNTER();
  EXPECT_GE(allocations_in([] { delete new volatile int(1); }), 1);
  EXPECT_GE(allocations_in([] {
              std::vector<double> v(100, 1.0);
              EXPECT_EQ(v[99], 1.0);
            }),
            1);
  EXPECT_GE(allocations_in([] {
              Eigen::MatrixXd M = Eigen::MatrixXd::Identity(40, 40);
              const Eigen::VectorXd y = M * Eigen::VectorXd::Ones(40);
              EXPECT_EQ(y.sum(), 40.0);
            }),
            1);
}

// x0 along a path that drives the MPC-like QP in and out of its input and state limits, so the
// solves add and drop rows (the paths that touch the factorization's workspace).
std::vector<Eigen::Vector2d> x0_path(int steps) {
  std::vector<Eigen::Vector2d> out;
  for (int k = 0; k < steps; ++k) {
    const double t = 0.07 * k;
    out.emplace_back(6.0 * std::sin(t), 4.0 * std::cos(1.3 * t) + 2.0 * std::sin(0.4 * t));
  }
  return out;
}

TEST(DenseQpWorkspace, WarmStartedSolvesAllocateNothingAndMatchTheAllocatingSolve) {
  SKIP_WITHOUT_COUNTER();
  const mpqp::testing::MpcLikeQp P = mpqp::testing::mpc_like(12, 0.1, 7);
  const mpqp::DenseQp qp(P.H, P.A);
  const std::vector<Eigen::Vector2d> path = x0_path(300);
  // The reference: the allocating path, warm-started the same way.
  std::vector<mpqp::QpResult> ref;
  std::vector<int> warm;
  long ref_allocations = 0;
  for (const Eigen::Vector2d& x0 : path) {
    const Eigen::VectorXd g = P.g(x0), b = P.b(x0);
    ref_allocations += allocations_in([&] { ref.push_back(qp.solve(g, b, warm)); });
    warm = ref.back().status == mpqp::QpStatus::Optimal ? ref.back().active : std::vector<int>{};
  }
  // The counter does catch the allocating path's results (so a zero below means something).
  EXPECT_GE(ref_allocations, static_cast<long>(path.size()));

  std::vector<Eigen::VectorXd> gs, bs;
  for (const Eigen::Vector2d& x0 : path) gs.push_back(P.g(x0)), bs.push_back(P.b(x0));
  mpqp::QpWorkspace ws;
  mpqp::QpResult out;
  std::vector<mpqp::QpResult> got(path.size());
  out.active.reserve(static_cast<std::size_t>(qp.n()));
  // The first solve sizes the workspace and the result.
  qp.solve(gs[0], bs[0], {}, ws, out);
  got[0] = out;
  long allocations = 0, max_active = 0, iterations = 0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    allocations += allocations_in([&] {
      if (out.status != mpqp::QpStatus::Optimal) out.active.clear();
      qp.solve(gs[k], bs[k], out.active, ws, out);  // warm-started from its own last working set
    });
    got[k] = out;
    max_active = std::max<long>(max_active, static_cast<long>(out.active.size()));
    iterations += out.iterations;
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GE(max_active, 3) << "the path should reach the limits";
  EXPECT_GT(iterations, 50) << "the warm starts should have rows to add and drop";
  for (std::size_t k = 0; k < path.size(); ++k) {
    ASSERT_EQ(got[k].status, ref[k].status) << "step " << k;
    EXPECT_EQ(got[k].active, ref[k].active) << "step " << k;
    EXPECT_EQ(got[k].iterations, ref[k].iterations) << "step " << k;
    EXPECT_EQ((got[k].z - ref[k].z).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    EXPECT_EQ((got[k].lambda - ref[k].lambda).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    EXPECT_EQ(got[k].objective, ref[k].objective) << "step " << k;
    EXPECT_LT(mpqp::kkt_residual(P.H, gs[k], P.A, bs[k], got[k].z, got[k].lambda), 1e-9);
  }
}

// Baseline (b) itself on the real grid's middle node with the shipped design: LeanBlockedMpc's
// FB and FF moves equal expl::OnlineMpc's (the allocating path) and, once warm, allocate nothing.
TEST(LeanBlockedMpc, RealNodeMovesEqualOnlineMpcWithoutAllocating) {
  SKIP_WITHOUT_COUNTER();
  const sim::OnlineGrid& g = test::real_online_grid();
  const int node = test::middle_node_with_one_variant(g);
  ASSERT_GE(node, 0);
  const expl::PointModel& m = g.models[static_cast<std::size_t>(node)][0];
  expl::OnlineMpc fb_ref(expl::MpcKind::Fb, m, m.design), ff_ref(expl::MpcKind::Ff, m, m.design);
  cli::benchrt::LeanBlockedMpc fb(expl::MpcKind::Fb, m), ff(expl::MpcKind::Ff, m);
  // Signals around the node's steady state, with set-point offsets large enough to saturate.
  struct Sig {
    Eigen::Vector2d x, x_prev, r, ubar, x_ff;
  };
  std::vector<Sig> sig;
  for (int k = 0; k < 400; ++k) {
    const double t = 0.05 * k;
    const Eigen::Vector2d off(0.8 * std::sin(t), 0.12 * std::cos(0.7 * t));
    Sig s;
    s.r = m.x_ss + off;
    s.x = m.x_ss + 0.5 * Eigen::Vector2d(off[0] * std::cos(0.3 * t), -off[1]);
    s.x_prev = s.x - Eigen::Vector2d(0.02 * std::sin(2 * t), 0.004 * std::cos(3 * t));
    s.ubar = m.u_ss + Eigen::Vector2d(10.0 * std::sin(0.2 * t), -8.0 * std::cos(0.25 * t));
    s.x_ff = m.x_ss + 0.8 * off;
    sig.push_back(s);
  }
  Eigen::Vector2d du = Eigen::Vector2d::Zero(), ut = Eigen::Vector2d::Zero();
  bool ok = fb.fb_move(sig[0].x, sig[0].x_prev, sig[0].r, sig[0].ubar, du) &&
            ff.ff_move(sig[0].x_ff, sig[0].r, ut);
  ASSERT_TRUE(ok);
  (void)fb_ref.fb_input(sig[0].x, sig[0].x_prev, sig[0].r, sig[0].ubar);
  (void)ff_ref.ff_input(sig[0].x_ff, sig[0].r);
  long allocations = 0, constrained = 0;
  for (std::size_t k = 1; k < sig.size(); ++k) {
    const Sig& s = sig[k];
    allocations += allocations_in([&] {
      ok = fb.fb_move(s.x, s.x_prev, s.r, s.ubar, du);
      ok = ff.ff_move(s.x_ff, s.r, ut) && ok;
    });
    ASSERT_TRUE(ok) << "step " << k;
    expl::OnlineStep fb_st, ff_st;
    fb_ref.fb_input(s.x, s.x_prev, s.r, s.ubar, &fb_st);
    ff_ref.ff_input(s.x_ff, s.r, &ff_st);
    ASSERT_TRUE(fb_st.ok() && ff_st.ok()) << "step " << k;
    // The warm-start check solves the same KKT system by another route: equal to rounding.
    EXPECT_LE((du - fb_st.move).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + fb_st.move.norm()))
        << "step " << k;
    EXPECT_LE((ut - ff_st.move).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + ff_st.move.norm()))
        << "step " << k;
    EXPECT_LE((fb.last().z - fb_st.z).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + fb_st.z.norm()))
        << "step " << k;
    if (!fb.last().active.empty()) ++constrained;
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(constrained, 20) << "the signals should reach the FB QP's limits";
  // Both routes ran: most warm starts are optimal as they stand, and the steps that cross into
  // another active set went to the dense QP (how many depends on the shipped weights: 3 of the
  // FF's with the tuned ones, more with the hand-set ones).
  for (const cli::benchrt::LeanBlockedMpc* q : {&fb, &ff}) {
    EXPECT_GT(q->warm_accepted(), q->dense_solves());
    EXPECT_GE(q->dense_solves(), 2) << (q == &fb ? "fb" : "ff");
  }
}

// The C runtime's step allocates nothing (issue 7: no heap), over a WHTC-like walk of the real
// grid in every mode.
TEST(RuntimeStep, AllocatesNothing) {
  SKIP_WITHOUT_COUNTER();
  const std::string bytes = read_file(test::unconstrained_blob_file());
  empc_ctrl c;
  ASSERT_EQ(empc_init(&c, bytes.data(), bytes.size()), EMPC_OK);
  const grids::Grid& grid = sim::test::real_grid();
  long allocations = 0, steps = 0;
  for (const int mode : {EMPC_MODE_FB, EMPC_MODE_LUT_FF, EMPC_MODE_MPC_FF}) {
    for (const grids::GridPoint& p : grid.points) {
      const empc_inputs in{p.r[0] * 0.98, p.r[1] * 1.02, p.n_e_rpm + 37.0, p.fuel_mg + 1.3, p.r[0],
                           p.r[1],        mode};
      empc_outputs out;
      allocations += allocations_in([&] { (void)empc_step(&c, &in, &out); });
      ++steps;
    }
  }
  EXPECT_GT(steps, 50);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
