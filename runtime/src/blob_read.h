#ifndef EMPC_BLOB_READ_H
#define EMPC_BLOB_READ_H
/* Reading the blob in place: byte by byte, little-endian, so neither the host's byte order nor
 * the blob's alignment matters (compilers turn these into single loads where that is allowed).
 * Private to the runtime. */
#include <string.h>

#include "empc/blob_format.h"
#include "empc/empc.h"

#define EMPC_READY 0x52454459u /* "READ" + "Y": set by a successful empc_init */

static inline uint32_t empc_rd_u32(const unsigned char* p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline uint32_t empc_word(const empc_ctrl* c, uint32_t index) {
  return empc_rd_u32(c->blob + c->words_offset + 4u * (size_t)index);
}

static inline double empc_scalar(const empc_ctrl* c, uint32_t index) {
  const unsigned char* p = c->blob + c->scalars_offset + (size_t)c->scalar_size * index;
  if (c->scalar_type == EMPC_SCALAR_FLOAT32) {
    uint32_t bits = empc_rd_u32(p);
    float f;
    memcpy(&f, &bits, sizeof f);
    return (double)f;
  } else {
    uint64_t bits = (uint64_t)empc_rd_u32(p) | ((uint64_t)empc_rd_u32(p + 4) << 32);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
  }
}

/* True for finite numbers; NaN and infinities fail x - x == 0 (no libm isfinite needed). */
static inline int empc_finite(double x) {
  return x - x == 0.0;
}

#endif /* EMPC_BLOB_READ_H */
