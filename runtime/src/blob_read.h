#ifndef EMPC_BLOB_READ_H
#define EMPC_BLOB_READ_H
/* Reading the blob in place: byte by byte, little-endian, so neither the host's byte order nor
 * the blob's alignment matters (compilers turn these into single loads where that is allowed).
 * Private to the runtime. */
#include <string.h>

#include "empc/blob_format.h"
#include "empc/empc.h"

#define EMPC_READY 0x52454459u /* "READ" + "Y": set by a successful empc_init */

/* On a little-endian host (known to GCC and clang at compile time) a memcpy is the load; any
 * other host assembles the bytes. */
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) && \
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define EMPC_HOST_LE 1
#else
#define EMPC_HOST_LE 0
#endif

static inline uint32_t empc_rd_u32(const unsigned char* p) {
#if EMPC_HOST_LE
  uint32_t v;
  memcpy(&v, p, sizeof v);
  return v;
#else
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
#endif
}

/* A 16-bit field: the low half of a little-endian word is its first two bytes. */
static inline uint32_t empc_rd_u16(const unsigned char* p) {
#if EMPC_HOST_LE
  uint16_t v;
  memcpy(&v, p, sizeof v);
  return v;
#else
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8);
#endif
}

static inline double empc_rd_f32(const unsigned char* p) {
  float f;
#if EMPC_HOST_LE
  memcpy(&f, p, sizeof f); /* one float load: no detour through an integer register */
#else
  const uint32_t bits = empc_rd_u32(p);
  memcpy(&f, &bits, sizeof f);
#endif
  return (double)f;
}

static inline double empc_rd_f64(const unsigned char* p) {
  uint64_t bits;
  double d;
#if EMPC_HOST_LE
  memcpy(&bits, p, sizeof bits);
#else
  bits = (uint64_t)empc_rd_u32(p) | ((uint64_t)empc_rd_u32(p + 4) << 32);
#endif
  memcpy(&d, &bits, sizeof d);
  return d;
}

static inline uint32_t empc_word(const empc_ctrl* c, uint32_t index) {
  return empc_rd_u32(c->blob + c->words_offset + 4u * (size_t)index);
}

static inline double empc_scalar(const empc_ctrl* c, uint32_t index) {
  const unsigned char* p = c->blob + c->scalars_offset + (size_t)c->scalar_size * index;
  return c->scalar_type == EMPC_SCALAR_FLOAT32 ? empc_rd_f32(p) : empc_rd_f64(p);
}

/* True for finite numbers; NaN and infinities fail x - x == 0 (no libm isfinite needed). */
static inline int empc_finite(double x) {
  return x - x == 0.0;
}

#endif /* EMPC_BLOB_READ_H */
