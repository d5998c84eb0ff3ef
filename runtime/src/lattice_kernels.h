#ifndef EMPC_LATTICE_KERNELS_H
#define EMPC_LATTICE_KERNELS_H
/* A lattice leaf's max-min without a branch per law: the min over a mask's laws of one output's
 * values. Private to the runtime; included by descent.h.
 *
 * The values of a leaf's laws for one output are stored in pairs (laws 2k, 2k + 1). A mask's two
 * bits of pair k pick one of four pads (0 for a law it names, +inf for one it does not), added to
 * the pair: min over the pairs is then the min over the mask's laws. Min and max are exact, so
 * the value is the one a loop over the mask's bits gives (up to the sign of a zero, which the
 * caller's + (s - s) makes +0 either way); a branch per bit mispredicted at every other law.
 * Every mask costs ceil(n / 2) pairs: bounded by the record's n, which init proved <= the
 * header's most laws. */
#include "step_kernels.h"

/* The four pads of a pair, indexed by the mask's two bits (bit 0: the pair's first law), as
 * +inf and 0 bit patterns (C99 has no infinity without math.h). */
typedef union lattice_pads {
  uint64_t bits[8];
  double d[8];
} lattice_pads;
#define EMPC_INF_BITS 0x7FF0000000000000ull
static const lattice_pads empc_lattice_pads = {
    {EMPC_INF_BITS, EMPC_INF_BITS, 0ull, EMPC_INF_BITS, EMPC_INF_BITS, 0ull, 0ull, 0ull}};

/* min over the laws that mask m names of val[0 .. 2 pairs - 1] (val's lanes past the record's n
 * finite, so that a pad makes them +inf). */
#if defined(__SSE2__) && EMPC_HOST_LE
/* Pair k of val with mask m's pads. */
EMPC_HOT __m128d padded_pair(const double* val, uint32_t m, const uint32_t k) {
  const __m128d pad = _mm_loadu_pd(empc_lattice_pads.d + 2u * ((m >> (2u * k)) & 3u));
  return _mm_add_pd(_mm_loadu_pd(val + 2u * k), pad);
}
/* The pairs past the first by a jump into straight code (init proved pairs <= 8): a loop's
 * test per pair cost more than the pairs' own work. */
EMPC_HOT double mask_min(const double* val, uint32_t m, const uint32_t pairs) {
  __m128d lo = padded_pair(val, m, 0);
  switch (pairs) {
    case 8:
      lo = _mm_min_pd(padded_pair(val, m, 7), lo); /* fall through */
    case 7:
      lo = _mm_min_pd(padded_pair(val, m, 6), lo); /* fall through */
    case 6:
      lo = _mm_min_pd(padded_pair(val, m, 5), lo); /* fall through */
    case 5:
      lo = _mm_min_pd(padded_pair(val, m, 4), lo); /* fall through */
    case 4:
      lo = _mm_min_pd(padded_pair(val, m, 3), lo); /* fall through */
    case 3:
      lo = _mm_min_pd(padded_pair(val, m, 2), lo); /* fall through */
    case 2:
      lo = _mm_min_pd(padded_pair(val, m, 1), lo); /* fall through */
    default:
      break;
  }
  return _mm_cvtsd_f64(_mm_min_sd(_mm_unpackhi_pd(lo, lo), lo));
}
#else
EMPC_HOT double mask_min(const double* val, uint32_t m, const uint32_t pairs) {
  const double* pad = empc_lattice_pads.d + 2u * (m & 3u);
  double lo0 = val[0] + pad[0], lo1 = val[1] + pad[1];
  uint32_t k;
  for (k = 1; k < pairs && k < EMPC_MAX_LATTICE_LAWS / 2; ++k) {
    const double a = val[2u * k] + (pad = empc_lattice_pads.d + 2u * ((m >> (2u * k)) & 3u))[0];
    const double b = val[2u * k + 1u] + pad[1];
    lo0 = a < lo0 ? a : lo0;
    lo1 = b < lo1 ? b : lo1;
  }
  return lo1 < lo0 ? lo1 : lo0;
}
#endif

#endif /* EMPC_LATTICE_KERNELS_H */
