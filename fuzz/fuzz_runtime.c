/* libFuzzer target on empc_init and empc_step. The input is a blob, optionally followed by step
 * inputs (the runtime ignores bytes after total_size, as it does flash padding). Each input is
 * tried twice: as it is (the CRC check sees the damage) and with its CRC made to match, so the
 * mutations reach every structural check behind it. Whatever init accepts is stepped: inputs are
 * taken from the trailing bytes, then from a fixed sweep that includes NaN, infinities and values
 * far outside the grid and the boxes. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "empc/blob_format.h"
#include "empc/crc32.h"
#include "empc/empc.h"

#define MAX_BLOB (1u << 20)

static uint32_t rd32(const uint8_t* p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void check_outputs(const empc_outputs* out) {
  /* a returned command is finite; a crash or sanitizer report is the failure we look for */
  if (!(out->u_egr - out->u_egr == 0.0) || !(out->u_vgt - out->u_vgt == 0.0)) __builtin_trap();
}

static void run_steps(empc_ctrl* c, const uint8_t* tail, size_t tail_len) {
  static const double sweep[][7] = {{1.2, 0.3, 1500, 50, 1.3, 0.25, EMPC_MODE_MPC_FF},
                                    {1.25, 0.31, 1510, 52, 1.3, 0.25, EMPC_MODE_MPC_FF},
                                    {NAN, 0.3, 1500, 50, 1.3, 0.25, EMPC_MODE_LUT_FF},
                                    {1.2, 0.3, INFINITY, 50, 1.3, 0.25, EMPC_MODE_FB},
                                    {1e300, -1e300, -1e9, 1e9, -1e300, 1e300, EMPC_MODE_MPC_FF},
                                    {0, 0, 0, 0, 0, 0, EMPC_MODE_FB},
                                    {3.0, 0.9, 99999, -5, 0.5, 0.0, EMPC_MODE_LUT_FF},
                                    {1.2, 0.3, 1500, 50, 1.3, 0.25, 7}};
  empc_outputs out;
  empc_inputs in;
  size_t i;
  for (i = 0; i < sizeof sweep / sizeof sweep[0]; ++i) {
    in.p_im = sweep[i][0];
    in.x_egr = sweep[i][1];
    in.speed = sweep[i][2];
    in.fuel = sweep[i][3];
    in.r_p_im = sweep[i][4];
    in.r_x_egr = sweep[i][5];
    in.mode = (int)sweep[i][6];
    if (empc_step(c, &in, &out) == EMPC_OK) check_outputs(&out);
  }
  /* trailing bytes: 6 doubles and a mode byte per step */
  while (tail_len >= 49) {
    double v[6];
    memcpy(v, tail, sizeof v);
    in.p_im = v[0];
    in.x_egr = v[1];
    in.speed = v[2];
    in.fuel = v[3];
    in.r_p_im = v[4];
    in.r_x_egr = v[5];
    in.mode = tail[48] % 4;
    if (empc_step(c, &in, &out) == EMPC_OK) check_outputs(&out);
    tail += 49;
    tail_len -= 49;
  }
}

static void try_blob(const uint8_t* data, size_t size) {
  empc_ctrl c;
  if (empc_init(&c, data, size) != EMPC_OK) return;
  {
    const uint32_t total = rd32(data + EMPC_H_TOTAL_SIZE);
    run_steps(&c, data + total, size - total);
  }
  empc_reset(&c);
  run_steps(&c, NULL, 0);
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static uint8_t copy[MAX_BLOB];
  uint32_t total, crc;
  try_blob(data, size);
  if (size < EMPC_BLOB_HEADER_SIZE || size > MAX_BLOB) return 0;
  memcpy(copy, data, size);
  total = rd32(copy + EMPC_H_TOTAL_SIZE);
  if (total < EMPC_H_CRC_START || total > size) return 0;
  crc = empc_crc32(0, copy + EMPC_H_CRC_START, total - EMPC_H_CRC_START);
  memcpy(copy + EMPC_H_CRC32, &crc, 4); /* little-endian hosts only: fine for a fuzzer */
  try_blob(copy, size);
  return 0;
}
