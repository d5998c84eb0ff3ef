/* An ECU-style use of the runtime: the blob is loaded once into a static buffer (on an ECU it
 * would be the flashed const array from `empc compile --export-c`), validated by empc_init, and
 * then one empc_step runs per 20 ms sample. Here the samples come from a CSV file:
 *
 *   p_im_bar,x_egr,speed_rpm,fuel_mg,r_p_im_bar,r_x_egr,mode      (mode: 0 FB, 1 LUT FF, 2 FF MPC)
 *
 * (a first line that does not start with a number is a header and skipped). For each sample one
 * line goes to stdout: step,u_egr,u_vgt,u_ff_egr,u_ff_vgt,flags.
 * Usage: ecu_loop controllers.blob inputs.csv */
#include <stdio.h>
#include <stdlib.h>

#include "empc/empc.h"

#define BLOB_CAPACITY (8u << 20) /* the 4 MB goal for a whole grid, with room to spare */

static unsigned char blob[BLOB_CAPACITY];

static size_t load(const char* path) {
  FILE* f = fopen(path, "rb");
  size_t n;
  if (f == NULL) {
    fprintf(stderr, "ecu_loop: cannot open %s\n", path);
    exit(1);
  }
  n = fread(blob, 1, sizeof blob, f);
  if (!feof(f)) {
    fprintf(stderr, "ecu_loop: %s is larger than %u bytes\n", path, BLOB_CAPACITY);
    exit(1);
  }
  fclose(f);
  return n;
}

int main(int argc, char** argv) {
  empc_ctrl ctrl;
  empc_status s;
  FILE* csv;
  char line[512];
  long step = 0, lineno = 0;
  if (argc != 3) {
    fprintf(stderr, "usage: ecu_loop controllers.blob inputs.csv\n");
    return 2;
  }
  s = empc_init(&ctrl, blob, load(argv[1]));
  if (s != EMPC_OK) {
    fprintf(stderr, "ecu_loop: %s: rejected: %s\n", argv[1], empc_status_name(s));
    return 1;
  }
  csv = fopen(argv[2], "r");
  if (csv == NULL) {
    fprintf(stderr, "ecu_loop: cannot open %s\n", argv[2]);
    return 1;
  }
  printf("step,u_egr,u_vgt,u_ff_egr,u_ff_vgt,flags\n");
  while (fgets(line, sizeof line, csv) != NULL) {
    empc_inputs in;
    empc_outputs out;
    ++lineno;
    if (sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%d", &in.p_im, &in.x_egr, &in.speed, &in.fuel,
               &in.r_p_im, &in.r_x_egr, &in.mode) != 7) {
      if (lineno == 1) continue; /* header */
      fprintf(stderr, "ecu_loop: %s:%ld: expected 7 comma-separated numbers\n", argv[2], lineno);
      fclose(csv);
      return 1;
    }
    s = empc_step(&ctrl, &in, &out);
    if (s != EMPC_OK) {
      fprintf(stderr, "ecu_loop: %s:%ld: step failed: %s\n", argv[2], lineno, empc_status_name(s));
      fclose(csv);
      return 1;
    }
    printf("%ld,%.6f,%.6f,%.6f,%.6f,0x%03x\n", step++, out.u_egr, out.u_vgt, out.u_ff[0],
           out.u_ff[1], (unsigned)out.flags);
  }
  fclose(csv);
  return 0;
}
