#ifndef EMPC_STEP_KERNELS_H
#define EMPC_STEP_KERNELS_H
/* The step's arithmetic on the blob's scalars: reading them, dot products, clamping onto a box,
 * blending node fields. Private to the runtime; included by the step's translation units.
 *
 * The step is written once and compiled for float32 and for float64 blobs: every reader below
 * takes the scalar type as a constant `f32` argument and is inlined into the step, which the
 * public entry points call with a literal 0 or 1. So no scalar read tests the type, and the inner
 * loops (fixed p, fixed type) unroll. */
#include "blob_read.h"
#include "empc/blob_format.h"
#if defined(__SSE2__) && EMPC_HOST_LE
#include <emmintrin.h> /* the compiler's own header: no library behind it */
#endif

#if defined(__GNUC__)
#define EMPC_HOT static inline __attribute__((always_inline))
/* Out of the hot path's line: a function the common path does not run (its call sites pass
 * constant p and scalar type, which the compiler propagates into a specialised copy). */
#define EMPC_APART static __attribute__((noinline))
#define EMPC_PREFETCH(ptr) __builtin_prefetch((ptr))
#define EMPC_UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define EMPC_HOT static inline
#define EMPC_APART static
#define EMPC_PREFETCH(ptr) ((void)(ptr))
#define EMPC_UNLIKELY(x) (x)
#endif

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
/* The dot products two lanes before their sum. */
EMPC_HOT __m128d dot_lanes(const unsigned char* p, const double* x, const uint32_t n,
                           const int f32) {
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
  return s;
}
EMPC_HOT double dot(const unsigned char* p, const double* x, const uint32_t n, const int f32) {
  const __m128d s = dot_lanes(p, x, n, f32);
  return _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s));
}
/* out = K x + k of the law at `k` (K nu x n row by row, then k): both rows' lane sums in one
 * addition and both offsets in one load, the same operations as dot per row and so the same
 * bits. */
EMPC_HOT void law_rows(const unsigned char* k, const double* x, const uint32_t n, const int f32,
                       double out[2]) {
  const size_t z = f32 ? 4u : 8u;
  const __m128d s0 = dot_lanes(k, x, n, f32), s1 = dot_lanes(k + z * n, x, n, f32);
  const __m128d r = _mm_add_pd(_mm_unpacklo_pd(s0, s1), _mm_unpackhi_pd(s0, s1));
  const unsigned char* const off = k + z * EMPC_NU * n;
  const __m128d o =
      f32 ? _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64((const __m128i*)(const void*)off)))
          : _mm_loadu_pd((const double*)(const void*)off);
  _mm_storeu_pd(out, _mm_add_pd(r, o));
}
#else
EMPC_HOT double dot(const unsigned char* p, const double* x, const uint32_t n, const int f32) {
  double a[EMPC_P_MAX];
  uint32_t m;
  for (m = 0; m < n; ++m) a[m] = rd_at(p + (f32 ? 4u : 8u) * m, f32) * x[m];
  if (n == 4) return (a[0] + a[2]) + (a[1] + a[3]);
  return ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]));
}
EMPC_HOT void law_rows(const unsigned char* k, const double* x, const uint32_t n, const int f32,
                       double out[2]) {
  const size_t z = f32 ? 4u : 8u;
  out[0] = dot(k, x, n, f32) + rd_at(k + z * EMPC_NU * n, f32);
  out[1] = dot(k + z * n, x, n, f32) + rd_at(k + z * (EMPC_NU * n + 1), f32);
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

#endif /* EMPC_STEP_KERNELS_H */
