/* empc_step and the step state. Reads only what empc_init validated. */
#include "blob_read.h"
#include "empc/blob_format.h"
#if defined(__SSE2__) && EMPC_HOST_LE
#include <emmintrin.h> /* the compiler's own header: no library behind it */
#endif

/* The step is written once and compiled twice, for float32 and for float64 blobs: every reader
 * below takes the scalar type as a constant `f32` argument and is inlined into step_typed, which
 * empc_step calls with a literal 0 or 1. So no scalar read tests the type, and the inner loops
 * (fixed p, fixed type) unroll. */
#if defined(__GNUC__)
#define EMPC_HOT static inline __attribute__((always_inline))
#define EMPC_PREFETCH(ptr) __builtin_prefetch((ptr))
#else
#define EMPC_HOT static inline
#define EMPC_PREFETCH(ptr) ((void)(ptr))
#endif

/* One corner of the grid cell: its node index and bilinear weight. */
typedef struct corner {
  uint32_t node;
  double w;
} corner;

EMPC_HOT double rd_at(const unsigned char* p, const int f32) {
  return f32 ? empc_rd_f32(p) : empc_rd_f64(p);
}

/* Where scalar i is. The hot loops take this pointer once per record and then read at constant
 * offsets from it: uint32 index arithmetic per element would cost an instruction per read. */
EMPC_HOT const unsigned char* scalar_at(const unsigned char* s, uint32_t i, const int f32) {
  return s + (f32 ? 4u : 8u) * (size_t)i;
}

EMPC_HOT double rd_scalar(const unsigned char* s, uint32_t i, const int f32) {
  return rd_at(scalar_at(s, i, f32), f32);
}

/* sum_m p[m] x[m] for a constant n (8 or 4). The descent is a chain of dependent levels and a
 * level's latency is that of its dot product, so the products are summed as a tree, not as one
 * running sum; the lanes are paired (m, m + n/2):
 *   n = 8: ((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7)),   n = 4: (a0 + a2) + (a1 + a3),
 * which is what two doubles at a time give: (a0, a1) + (a4, a5) etc., then the two lanes. With
 * SSE2 (every x86-64) it is written so: a float32 record is loaded four floats at a time and
 * widened two at a time (cvtps2pd), where the compiler on its own widened one float per
 * instruction out of a stack copy. Same products, same order: the same bits as the portable
 * loop below. */
#if defined(__SSE2__) && EMPC_HOST_LE
EMPC_HOT __m128d mul2_f32(const __m128 f, const double* x) {
  return _mm_mul_pd(_mm_cvtps_pd(f), _mm_loadu_pd(x));
}
EMPC_HOT double dot(const unsigned char* p, const double* x, const uint32_t n, const int f32) {
  __m128d s;
  if (f32) {
    const __m128 f0 = _mm_loadu_ps((const float*)(const void*)p);
    const __m128d a01 = mul2_f32(f0, x), a23 = mul2_f32(_mm_movehl_ps(f0, f0), x + 2);
    if (n == 4) {
      s = _mm_add_pd(a01, a23);
    } else {
      const __m128 f1 = _mm_loadu_ps((const float*)(const void*)(p + 16));
      const __m128d a45 = mul2_f32(f1, x + 4), a67 = mul2_f32(_mm_movehl_ps(f1, f1), x + 6);
      s = _mm_add_pd(_mm_add_pd(a01, a45), _mm_add_pd(a23, a67));
    }
  } else {
    const double* d = (const double*)(const void*)p;
    const __m128d a01 = _mm_mul_pd(_mm_loadu_pd(d), _mm_loadu_pd(x));
    const __m128d a23 = _mm_mul_pd(_mm_loadu_pd(d + 2), _mm_loadu_pd(x + 2));
    if (n == 4) {
      s = _mm_add_pd(a01, a23);
    } else {
      const __m128d a45 = _mm_mul_pd(_mm_loadu_pd(d + 4), _mm_loadu_pd(x + 4));
      const __m128d a67 = _mm_mul_pd(_mm_loadu_pd(d + 6), _mm_loadu_pd(x + 6));
      s = _mm_add_pd(_mm_add_pd(a01, a45), _mm_add_pd(a23, a67));
    }
  }
  return _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s));
}
#else
EMPC_HOT double dot(const unsigned char* p, const double* x, const uint32_t n, const int f32) {
  double a[EMPC_P_MAX];
  uint32_t m;
  for (m = 0; m < n; ++m) a[m] = rd_at(p + (f32 ? 4u : 8u) * m, f32) * x[m];
  if (n == 4) return (a[0] + a[2]) + (a[1] + a[3]);
  return ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]));
}
#endif

/* Clamps theta[0..n-1] onto the box [lb, ub] (bx: lb then ub, n each; init proved lb <= ub);
 * returns 1 if it moved. A NaN (from overflowing inputs) becomes lb. */
#if defined(__SSE2__) && EMPC_HOST_LE
EMPC_HOT __m128d bound2(const unsigned char* p, const uint32_t i, const int f32) {
  /* scalars i, i+1 of a box half, widened; a float pair is one 8-byte load */
  return f32 ? _mm_cvtps_pd(
                   _mm_castsi128_ps(_mm_loadl_epi64((const __m128i*)(const void*)(p + 4u * i))))
             : _mm_loadu_pd((const double*)(const void*)(p + 8u * i));
}
EMPC_HOT int clamp_theta(double* theta, const unsigned char* bx, const uint32_t n, const int f32) {
  const unsigned char* const ub = bx + (f32 ? 4u : 8u) * n;
  __m128d moved = _mm_setzero_pd();
  uint32_t m;
  for (m = 0; m < n; m += 2) {
    const __m128d t = _mm_loadu_pd(theta + m);
    /* max(t, lb) gives lb for t NaN; min(., ub) then ub above it: the scalar rule's values */
    const __m128d c = _mm_min_pd(_mm_max_pd(t, bound2(bx, m, f32)), bound2(ub, m, f32));
    moved = _mm_or_pd(moved, _mm_cmpneq_pd(c, t)); /* NaN != anything: flagged */
    _mm_storeu_pd(theta + m, c);
  }
  return _mm_movemask_pd(moved) != 0;
}
#else
EMPC_HOT int clamp_theta(double* theta, const unsigned char* bx, const uint32_t n, const int f32) {
  const size_t z = f32 ? 4u : 8u;
  uint32_t m;
  int clamped = 0;
  for (m = 0; m < n; ++m) {
    const double lb = rd_at(bx + z * m, f32), ub = rd_at(bx + z * (n + m), f32);
    if (!(theta[m] >= lb)) {
      theta[m] = lb;
      clamped = 1;
    } else if (theta[m] > ub) {
      theta[m] = ub;
      clamped = 1;
    }
  }
  return clamped;
}
#endif

/* Index of the cell containing v on a strictly increasing axis of n >= 2 points (clamped onto
 * it) and the position t in [0, 1] inside it, by bisection. Returns 1 when v had to be clamped. */
EMPC_HOT int locate_axis(const unsigned char* s, uint32_t axis, uint32_t n, double v,
                         uint32_t* cell, double* t, const int f32) {
  const double lo = rd_scalar(s, axis, f32), hi = rd_scalar(s, axis + n - 1, f32);
  uint32_t a = 0, b = n - 1; /* invariant: axis[a] <= v, and v < axis[b] or b = n - 1 */
  double xa, xb;
  int clamped = 0;
  if (v < lo) {
    v = lo;
    clamped = 1;
  } else if (v > hi) {
    v = hi;
    clamped = 1;
  }
  while (b - a > 1) {
    const uint32_t mid = (a + b) / 2;
    if (rd_scalar(s, axis + mid, f32) <= v) {
      a = mid;
    } else {
      b = mid;
    }
  }
  xa = rd_scalar(s, axis + a, f32);
  xb = rd_scalar(s, axis + a + 1, f32);
  *cell = a;
  *t = (v - xa) / (xb - xa);
  if (!(*t >= 0.0)) *t = 0.0; /* rounding, or an overflowing b - a: v is inside [a, b] */
  if (*t > 1.0) *t = 1.0;
  return clamped;
}

/* A controller's record, read once into locals. */
typedef struct ctrl_view {
  const unsigned char* splits; /* its split records */
  const unsigned char* hp;     /* its hyperplanes */
  const unsigned char* law;    /* its laws */
  const unsigned char* box;    /* theta_lb then theta_ub */
  uint32_t root, root_hp, depth;
} ctrl_view;

EMPC_HOT const unsigned char* ctrl_record(const empc_ctrl* c, uint32_t ctrl) {
  return c->blob + c->words_offset + 4u * ((size_t)c->ctrl_words + (size_t)ctrl * EMPC_CTRL_WORDS);
}

EMPC_HOT ctrl_view view_controller(const empc_ctrl* c, uint32_t ctrl, const int f32) {
  const unsigned char* const s = c->blob + c->scalars_offset;
  const unsigned char* const wd = c->blob + c->words_offset;
  const unsigned char* const rec = ctrl_record(c, ctrl);
  ctrl_view v;
  v.splits = wd + 4u * ((size_t)c->tree_words +
                        (size_t)empc_rd_u32(rec + 4u * EMPC_C_SPLIT_FIRST) * EMPC_TREE_WORDS);
  v.hp = scalar_at(s, empc_rd_u32(rec + 4u * EMPC_C_HP_FIRST), f32);
  v.law = scalar_at(s, empc_rd_u32(rec + 4u * EMPC_C_LAW_FIRST), f32);
  v.box = scalar_at(s, empc_rd_u32(rec + 4u * EMPC_C_BOX), f32);
  v.root = empc_rd_u32(rec + 4u * EMPC_C_ROOT);
  v.root_hp = empc_rd_u32(rec + 4u * EMPC_C_ROOT_HP);
  v.depth = empc_rd_u32(rec + 4u * EMPC_C_DEPTH);
  return v;
}

/* Where the split record, hyperplane or law at a byte offset of a tree is (blob_format.h: the
 * offsets are stored so that finding a record is one addition). */
EMPC_HOT const unsigned char* split_at(const ctrl_view* v, uint32_t ref) {
  return v->splits + ref;
}
EMPC_HOT const unsigned char* hp_at(const ctrl_view* v, uint32_t hp) {
  return v->hp + hp;
}
EMPC_HOT const unsigned char* law_at(const ctrl_view* v, uint32_t law) {
  return v->law + law;
}

/* Requests what a descent of this controller reads first: the box, the root's record and its
 * hyperplane. The feedback's controllers are known before the feedforward is computed, so their
 * first reads can be on their way while the feedforward's trees are descended. */
EMPC_HOT void prefetch_start(const ctrl_view* v, const uint32_t p, const int f32) {
  EMPC_PREFETCH(v->box);
  EMPC_PREFETCH(v->box + (f32 ? 4u : 8u) * (2u * p - 1u)); /* theta_ub's end: maybe a line on */
  EMPC_PREFETCH(split_at(v, 0));
  EMPC_PREFETCH(hp_at(v, v->root_hp));
}

/* One level: which child of split `ref` (hyperplane `hp`) theta lies on, as that child's
 * reference and hyperplane; going left means a' theta <= b. The side picks the word pair by
 * arithmetic, not by a branch. */
EMPC_HOT void descend(const ctrl_view* v, uint32_t* ref, uint32_t* hp, const double* theta,
                      const uint32_t p, const int f32) {
  const unsigned char* const rec = split_at(v, *ref);
  const unsigned char* const h = hp_at(v, *hp);
  const size_t side = dot(h, theta, p, f32) > rd_at(h + (f32 ? 4u : 8u) * p, f32);
  *ref = empc_rd_u32(rec + 8u * side);
  *hp = empc_rd_u32(rec + 8u * side + 4u);
}

/* The law (its offset) a descent ended at. After a successful init every descent ends at a leaf
 * within its depth; law 0 (which init proved exists) keeps even a broken promise inside the
 * blob. */
EMPC_HOT uint32_t leaf_law(uint32_t ref) {
  return (ref & EMPC_TREE_LEAF) ? ref & ~EMPC_TREE_LEAF : 0u;
}

/* What a descent reads next at child `ref`: its split record, or a leaf's law. */
EMPC_HOT const unsigned char* child_at(const ctrl_view* v, uint32_t ref) {
  return (ref & EMPC_TREE_LEAF) ? law_at(v, ref & ~EMPC_TREE_LEAF) : split_at(v, ref);
}

/* out = K theta + k of the law at offset `law`. */
EMPC_HOT void eval_law(const ctrl_view* v, uint32_t law, const double* theta, double out[2],
                       const uint32_t p, const int f32) {
  const size_t z = f32 ? 4u : 8u;
  const unsigned char* const k = law_at(v, law);
  out[0] = dot(k, theta, p, f32) + rd_at(k + z * EMPC_NU * p, f32);
  out[1] = dot(k + z * p, theta, p, f32) + rd_at(k + z * (EMPC_NU * p + 1), f32);
}

/* Clamps theta onto the controller's box (returns 1 if it moved), descends its tree and
 * evaluates the leaf's law: out = K theta + k. Returns the levels descended in *levels. p is a
 * constant (init proved the controller has it). */
EMPC_HOT int eval_controller(const empc_ctrl* c, uint32_t ctrl, double* theta, double out[2],
                             uint32_t* levels, const uint32_t p, const int f32) {
  const ctrl_view v = view_controller(c, ctrl, f32);
  uint32_t lvl, ref = v.root, hp = v.root_hp;
  const int clamped = clamp_theta(theta, v.box, p, f32);
  /* init proved every path reaches a leaf within `depth` levels; the bound makes it explicit */
  for (lvl = 0; lvl < v.depth && !(ref & EMPC_TREE_LEAF); ++lvl)
    descend(&v, &ref, &hp, theta, p, f32);
  *levels = lvl;
  eval_law(&v, leaf_law(ref), theta, out, p, f32);
  return clamped;
}

/* The four corners' controllers of one kind at once: each theta clamped onto its box, the four
 * trees descended in lockstep, then the laws. The four descents are independent chains of
 * dependent loads; interleaved level by level the processor overlaps them, where one after the
 * other each waited for its own loads (and a mispredicted leaf exit) before the next began.
 * Returns 1 if some theta was clamped; levels[n] as eval_controller. */
EMPC_HOT int eval_corners(const ctrl_view v[4], double theta[4][EMPC_P_MAX], double out[4][2],
                          uint32_t levels[4], const uint32_t p, const int f32) {
  uint32_t ref[4], hp[4], n, lvl, deepest = 0;
  int clamped = 0;
  for (n = 0; n < 4; ++n) {
    ref[n] = v[n].root;
    hp[n] = v[n].root_hp;
    levels[n] = 0;
    if (v[n].depth > deepest) deepest = v[n].depth;
    clamped |= clamp_theta(theta[n], v[n].box, p, f32);
  }
  /* init proved every path of a tree reaches a leaf within its depth, so within `deepest`
   * levels every corner is at a leaf; the bound makes it explicit. */
  for (lvl = 0; lvl < deepest; ++lvl) {
    uint32_t walking = 0;
    for (n = 0; n < 4; ++n) {
      if (ref[n] & EMPC_TREE_LEAF) continue;
      {
        /* Fetch the next level while this one's dot product runs: the split's record names
         * both children and their hyperplanes, so what the next level reads (a child split's
         * record and hyperplane, or a leaf's law) can be requested now, one memory access ahead
         * of the descent. A leaf child's hyperplane word is 0: the root's, in the cache anyway. */
        const unsigned char* const rec = split_at(&v[n], ref[n]);
        EMPC_PREFETCH(child_at(&v[n], empc_rd_u32(rec)));
        EMPC_PREFETCH(child_at(&v[n], empc_rd_u32(rec + 8u)));
        EMPC_PREFETCH(hp_at(&v[n], empc_rd_u32(rec + 4u)));
        EMPC_PREFETCH(hp_at(&v[n], empc_rd_u32(rec + 12u)));
      }
      descend(&v[n], &ref[n], &hp[n], theta[n], p, f32);
      ++levels[n];
      walking = 1;
    }
    if (!walking) break;
  }
  for (n = 0; n < 4; ++n) eval_law(&v[n], leaf_law(ref[n]), theta[n], out[n], p, f32);
  return clamped;
}

EMPC_HOT double node_field(const empc_ctrl* c, uint32_t node, uint32_t field, const int f32) {
  return rd_scalar(c->blob + c->scalars_offset, c->node_scalars + node * EMPC_NODE_SCALARS + field,
                   f32);
}

/* acc[i] += w * field[first + i] of `node` for i < count (count even; the fields in one run). */
#if defined(__SSE2__) && EMPC_HOST_LE
EMPC_HOT void blend_fields(const empc_ctrl* c, uint32_t node, uint32_t first, const uint32_t count,
                           const double w, double* acc, const int f32) {
  const unsigned char* const f = scalar_at(c->blob + c->scalars_offset,
                                           c->node_scalars + node * EMPC_NODE_SCALARS + first, f32);
  const __m128d w2 = _mm_set1_pd(w);
  uint32_t i;
  for (i = 0; i < count; i += 2) {
    const __m128d v = f32 ? _mm_cvtps_pd(_mm_castsi128_ps(
                                _mm_loadl_epi64((const __m128i*)(const void*)(f + 4u * i))))
                          : _mm_loadu_pd((const double*)(const void*)(f + 8u * i));
    _mm_storeu_pd(acc + i, _mm_add_pd(_mm_loadu_pd(acc + i), _mm_mul_pd(w2, v)));
  }
}
#else
EMPC_HOT void blend_fields(const empc_ctrl* c, uint32_t node, uint32_t first, const uint32_t count,
                           const double w, double* acc, const int f32) {
  uint32_t i;
  for (i = 0; i < count; ++i) acc[i] += w * node_field(c, node, first + i, f32);
}
#endif

/* Finds the cell's four corners and their weights out of rho; returns the flags it raised. */
EMPC_HOT uint32_t find_corners(const empc_ctrl* c, double speed, double fuel, corner k[4],
                               const int f32) {
  const unsigned char* const s = c->blob + c->scalars_offset;
  uint32_t i, j, flags = 0;
  double ts, tf;
  if (locate_axis(s, c->speed_axis, c->n_speed, speed, &i, &ts, f32)) flags |= EMPC_F_RHO_CLAMPED;
  if (locate_axis(s, c->fuel_axis, c->n_fuel, fuel, &j, &tf, f32)) flags |= EMPC_F_RHO_CLAMPED;
  k[0].node = i * c->n_fuel + j;
  k[0].w = (1.0 - ts) * (1.0 - tf);
  k[1].node = (i + 1) * c->n_fuel + j;
  k[1].w = ts * (1.0 - tf);
  k[2].node = i * c->n_fuel + j + 1;
  k[2].w = (1.0 - ts) * tf;
  k[3].node = (i + 1) * c->n_fuel + j + 1;
  k[3].w = ts * tf;
  return flags;
}

static void hold_default(empc_ctrl* c) {
  c->u_prev[0] = empc_scalar(c, c->node_scalars + EMPC_NS_U_SS);
  c->u_prev[1] = empc_scalar(c, c->node_scalars + EMPC_NS_U_SS + 1);
}

void empc_reset(empc_ctrl* c) {
  if (c == NULL || c->ready != EMPC_READY) return;
  c->have_prev = 0;
  c->last_mode = -1;
  c->x_prev[0] = c->x_prev[1] = 0.0;
  c->u_ff_prev[0] = c->u_ff_prev[1] = 0.0;
  c->x_ff[0] = c->x_ff[1] = 0.0;
  hold_default(c);
}

void empc_reset_to(empc_ctrl* c, double u_egr, double u_vgt) {
  if (c == NULL || c->ready != EMPC_READY) return;
  empc_reset(c);
  if (empc_finite(u_egr) && empc_finite(u_vgt)) {
    c->u_prev[0] = u_egr;
    c->u_prev[1] = u_vgt;
  }
}

static int inputs_finite(const empc_inputs* in) {
  return empc_finite(in->p_im) && empc_finite(in->x_egr) && empc_finite(in->speed) &&
         empc_finite(in->fuel) && empc_finite(in->r_p_im) && empc_finite(in->r_x_egr);
}

EMPC_HOT empc_status step_typed(empc_ctrl* c, const empc_inputs* in, empc_outputs* out,
                                const int f32) {
  corner k[4];
  ctrl_view fb[4];
  double x[2], r[2], u_ff[2] = {0.0, 0.0}, du0[2] = {0.0, 0.0}, ubar[2], u[2];
  /* The bilinearly interpolated node fields x_ss[2], u_ss[2], A[4], B[4] (their blob order). */
  double lpv[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const double* const x_ss = lpv + EMPC_NS_X_SS;
  const double* const u_ss = lpv + EMPC_NS_U_SS;
  const double* const A = lpv + EMPC_NS_A;
  const double* const B = lpv + EMPC_NS_B;
  uint32_t flags = 0, levels = 0, macs = 0, n, m, variant[4];
  if (in->mode != EMPC_MODE_FB && in->mode != EMPC_MODE_LUT_FF && in->mode != EMPC_MODE_MPC_FF) {
    return EMPC_E_MODE;
  }
  if (!inputs_finite(in)) {
    /* hold: the state is left as it was, so the next good step continues from here */
    out->u_egr = c->u_prev[0];
    out->u_vgt = c->u_prev[1];
    out->u_ff[0] = c->u_ff_prev[0];
    out->u_ff[1] = c->u_ff_prev[1];
    out->du0[0] = out->du0[1] = 0.0;
    out->flags = EMPC_F_BAD_INPUT;
    out->levels = 0;
    out->macs = 0;
    return EMPC_OK;
  }
  x[0] = in->p_im;
  x[1] = in->x_egr;
  r[0] = in->r_p_im;
  r[1] = in->r_x_egr;
  if (!c->have_prev) {
    flags |= EMPC_F_FIRST_STEP;
    c->x_prev[0] = x[0];
    c->x_prev[1] = x[1];
  }
  /* Entering FF MPC mode (or starting in it) starts the FF model at the measurement. */
  if (in->mode == EMPC_MODE_MPC_FF && (!c->have_prev || c->last_mode != EMPC_MODE_MPC_FF)) {
    c->x_ff[0] = x[0];
    c->x_ff[1] = x[1];
  }
  flags |= find_corners(c, in->speed, in->fuel, k, f32);

  /* Interpolated node data and the tuning variant of each corner (by the measured x_egr). */
  for (n = 0; n < 4; ++n) {
    const uint32_t node = k[n].node;
    const double w = k[n].w;
    variant[n] = x[1] >= node_field(c, node, EMPC_NS_X_EGR_SPLIT, f32) ? 1u : 0u;
    if (w > 0.0) {
      if (variant[n]) flags |= EMPC_F_VARIANT1;
      if (!(empc_word(c, c->node_words + node * EMPC_NODE_WORDS + EMPC_NW_FLAGS) &
            EMPC_NODE_FEASIBLE)) {
        flags |= EMPC_F_INFEASIBLE_NODE;
      }
    }
    /* Only what the mode uses: u_ss for the LUT feedforward, all of them for the FF model. */
    if (in->mode == EMPC_MODE_MPC_FF) {
      blend_fields(c, node, EMPC_NS_X_SS, 12u, w, lpv, f32);
    } else if (in->mode == EMPC_MODE_LUT_FF) {
      blend_fields(c, node, EMPC_NS_U_SS, 2u, w, lpv + EMPC_NS_U_SS, f32);
    }
  }

  /* The feedback's controllers, and their first reads requested (see prefetch_start). */
  for (n = 0; n < 4; ++n) {
    fb[n] = view_controller(
        c, empc_word(c, c->node_words + k[n].node * EMPC_NODE_WORDS + EMPC_NW_FB + variant[n]),
        f32);
    prefetch_start(&fb[n], EMPC_P_FB, f32);
  }

  /* Feedforward. */
  if (in->mode == EMPC_MODE_LUT_FF) {
    u_ff[0] = u_ss[0];
    u_ff[1] = u_ss[1];
  } else if (in->mode == EMPC_MODE_MPC_FF) {
    ctrl_view ff[4];
    uint32_t lv[4];
    double theta[4][EMPC_P_MAX], ut[4][2];
    for (n = 0; n < 4; ++n) {
      const uint32_t node = k[n].node;
      ff[n] = view_controller(
          c, empc_word(c, c->node_words + node * EMPC_NODE_WORDS + EMPC_NW_FF + variant[n]), f32);
      for (m = 0; m < 2; ++m) {
        const double xs = node_field(c, node, EMPC_NS_X_SS + m, f32);
        theta[n][m] = c->x_ff[m] - xs;
        theta[n][2 + m] = r[m] - xs;
      }
    }
    if (eval_corners(ff, theta, ut, lv, EMPC_P_FF, f32)) flags |= EMPC_F_THETA_FF_CLAMPED;
    for (n = 0; n < 4; ++n) {
      levels += lv[n];
      macs += (lv[n] + EMPC_NU) * EMPC_P_FF;
      for (m = 0; m < 2; ++m) {
        u_ff[m] += k[n].w * (node_field(c, k[n].node, EMPC_NS_U_SS + m, f32) + ut[n][m]);
      }
    }
  }
  /* A changed mode (or the first step) takes the new feedforward as its own previous value, so
   * switching does not kick the command. */
  for (m = 0; m < 2; ++m) {
    const double ff_prev = (!c->have_prev || c->last_mode != in->mode) ? u_ff[m] : c->u_ff_prev[m];
    ubar[m] = c->u_prev[m] + u_ff[m] - ff_prev;
  }

  /* Feedback: theta_fb = [dx, e, x_prev, ubar_prev], the same for every corner. */
  {
    uint32_t lv[4];
    double theta[4][EMPC_P_MAX], d[4][2];
    for (n = 0; n < 4; ++n) {
      for (m = 0; m < 2; ++m) {
        theta[n][m] = x[m] - c->x_prev[m];
        theta[n][2 + m] = x[m] - r[m];
        theta[n][4 + m] = c->x_prev[m];
        theta[n][6 + m] = ubar[m];
      }
    }
    if (eval_corners(fb, theta, d, lv, EMPC_P_FB, f32)) flags |= EMPC_F_THETA_FB_CLAMPED;
    for (n = 0; n < 4; ++n) {
      levels += lv[n];
      macs += (lv[n] + EMPC_NU) * EMPC_P_FB;
      du0[0] += k[n].w * d[n][0];
      du0[1] += k[n].w * d[n][1];
    }
  }

  for (m = 0; m < 2; ++m) {
    const double lo = rd_scalar(c->blob + c->scalars_offset, c->limits + m, f32);
    const double hi = rd_scalar(c->blob + c->scalars_offset, c->limits + 2 + m, f32);
    u[m] = ubar[m] + du0[m];
    if (u[m] < lo) {
      u[m] = lo;
      flags |= EMPC_F_U_CLAMPED;
    } else if (u[m] > hi) {
      u[m] = hi;
      flags |= EMPC_F_U_CLAMPED;
    }
  }

  /* Numbers of a valid blob can still overflow (huge coefficients times huge theta): never let
   * a non-finite value out or into the state; hold the last command instead. */
  if (!empc_finite(u[0]) || !empc_finite(u[1]) || !empc_finite(u_ff[0]) || !empc_finite(u_ff[1]) ||
      !empc_finite(ubar[0]) || !empc_finite(ubar[1])) {
    out->u_egr = c->u_prev[0];
    out->u_vgt = c->u_prev[1];
    out->u_ff[0] = c->u_ff_prev[0];
    out->u_ff[1] = c->u_ff_prev[1];
    out->du0[0] = out->du0[1] = 0.0;
    out->flags = flags | EMPC_F_NUMERIC;
    out->levels = levels;
    out->macs = macs;
    return EMPC_OK;
  }

  /* FF model, with the bilinearly interpolated LPV model and steady state:
   * x_ff(k+1) = x_ss + A (x_ff - x_ss) + B (u_ff - u_ss). */
  if (in->mode == EMPC_MODE_MPC_FF) {
    const double xt0 = c->x_ff[0] - x_ss[0], xt1 = c->x_ff[1] - x_ss[1];
    const double ut0 = u_ff[0] - u_ss[0], ut1 = u_ff[1] - u_ss[1];
    c->x_ff[0] = x_ss[0] + A[0] * xt0 + A[1] * xt1 + B[0] * ut0 + B[1] * ut1;
    c->x_ff[1] = x_ss[1] + A[2] * xt0 + A[3] * xt1 + B[2] * ut0 + B[3] * ut1;
    if (!empc_finite(c->x_ff[0]) || !empc_finite(c->x_ff[1])) {
      c->x_ff[0] = x[0]; /* the model diverged: restart it at the measurement */
      c->x_ff[1] = x[1];
      flags |= EMPC_F_NUMERIC;
    }
  }

  c->x_prev[0] = x[0];
  c->x_prev[1] = x[1];
  c->u_prev[0] = u[0];
  c->u_prev[1] = u[1];
  c->u_ff_prev[0] = u_ff[0];
  c->u_ff_prev[1] = u_ff[1];
  c->have_prev = 1;
  c->last_mode = in->mode;

  out->u_egr = u[0];
  out->u_vgt = u[1];
  out->u_ff[0] = u_ff[0];
  out->u_ff[1] = u_ff[1];
  out->du0[0] = du0[0];
  out->du0[1] = du0[1];
  out->flags = flags;
  out->levels = levels;
  out->macs = macs;
  return EMPC_OK;
}

empc_status empc_step(empc_ctrl* c, const empc_inputs* in, empc_outputs* out) {
  if (c == NULL || in == NULL || out == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  return c->scalar_type == EMPC_SCALAR_FLOAT32 ? step_typed(c, in, out, 1)
                                               : step_typed(c, in, out, 0);
}

empc_status empc_steady_state(const empc_ctrl* c, double speed, double fuel, double x_ss[2],
                              double u_ss[2]) {
  corner k[4];
  uint32_t n, m;
  if (c == NULL || x_ss == NULL || u_ss == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  speed = empc_finite(speed) ? speed : 0.0;
  fuel = empc_finite(fuel) ? fuel : 0.0;
  if (c->scalar_type == EMPC_SCALAR_FLOAT32) {
    find_corners(c, speed, fuel, k, 1);
  } else {
    find_corners(c, speed, fuel, k, 0);
  }
  for (m = 0; m < 2; ++m) {
    x_ss[m] = u_ss[m] = 0.0;
    for (n = 0; n < 4; ++n) {
      x_ss[m] += k[n].w *
                 empc_scalar(c, c->node_scalars + k[n].node * EMPC_NODE_SCALARS + EMPC_NS_X_SS + m);
      u_ss[m] += k[n].w *
                 empc_scalar(c, c->node_scalars + k[n].node * EMPC_NODE_SCALARS + EMPC_NS_U_SS + m);
    }
  }
  return EMPC_OK;
}

empc_status empc_eval_node(const empc_ctrl* c, uint32_t node, uint32_t kind, uint32_t variant,
                           const double* theta, double move[2], int* clamped) {
  double t[EMPC_P_FB];
  uint32_t m, ctrl, levels;
  const uint32_t p = kind == 0u ? EMPC_P_FB : EMPC_P_FF;
  int moved;
  if (c == NULL || theta == NULL || move == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  if (node >= c->n_speed * c->n_fuel || kind > 1u || variant > 1u) return EMPC_E_INDEX;
  for (m = 0; m < p; ++m) {
    if (!empc_finite(theta[m])) return EMPC_E_VALUE;
    t[m] = theta[m];
  }
  ctrl = empc_word(
      c, c->node_words + node * EMPC_NODE_WORDS + (kind == 0u ? EMPC_NW_FB : EMPC_NW_FF) + variant);
  if (c->scalar_type == EMPC_SCALAR_FLOAT32) {
    moved = kind == 0u ? eval_controller(c, ctrl, t, move, &levels, EMPC_P_FB, 1)
                       : eval_controller(c, ctrl, t, move, &levels, EMPC_P_FF, 1);
  } else {
    moved = kind == 0u ? eval_controller(c, ctrl, t, move, &levels, EMPC_P_FB, 0)
                       : eval_controller(c, ctrl, t, move, &levels, EMPC_P_FF, 0);
  }
  if (clamped != NULL) *clamped = moved;
  return EMPC_OK;
}

empc_status empc_get_state(const empc_ctrl* c, empc_state* state) {
  uint32_t m;
  if (c == NULL || state == NULL) return EMPC_E_NULL;
  if (c->ready != EMPC_READY) return EMPC_E_NOT_INIT;
  state->have_prev = c->have_prev;
  state->last_mode = c->last_mode;
  for (m = 0; m < 2; ++m) {
    state->x_prev[m] = c->x_prev[m];
    state->u_prev[m] = c->u_prev[m];
    state->u_ff_prev[m] = c->u_ff_prev[m];
    state->x_ff[m] = c->x_ff[m];
  }
  return EMPC_OK;
}

const char* empc_status_name(empc_status s) {
  switch (s) {
    case EMPC_OK:
      return "ok";
    case EMPC_E_NULL:
      return "null argument";
    case EMPC_E_TRUNCATED:
      return "truncated blob";
    case EMPC_E_MAGIC:
      return "bad magic";
    case EMPC_E_VERSION:
      return "unsupported version";
    case EMPC_E_CRC:
      return "CRC mismatch";
    case EMPC_E_HEADER:
      return "bad header";
    case EMPC_E_RANGE:
      return "table out of range";
    case EMPC_E_INDEX:
      return "index out of range";
    case EMPC_E_TREE:
      return "malformed tree";
    case EMPC_E_VALUE:
      return "bad value";
    case EMPC_E_NOT_INIT:
      return "not initialised";
    case EMPC_E_MODE:
      return "bad mode";
  }
  return "unknown status";
}
