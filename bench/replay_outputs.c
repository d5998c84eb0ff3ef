/* Replays an input sequence that `empc bench runtime --save-sequences DIR` wrote (DIR/MODE.bin:
 * the start command, then one empc_inputs per step, host byte order) on a blob and writes every
 * step's whole empc_outputs to OUT, so that two runtimes can be compared byte for byte (`cmp`).
 * Not built by CMake: compile it against each runtime to compare, e.g.
 *   gcc -O2 -std=c99 -I runtime/include bench/replay_outputs.c runtime/src/ *.c -o replay_new
 * (no space before *.c), then `replay_new BLOB DIR/mpc-ff.bin new.out` and `cmp old.out new.out`.
 * docs/runtime.md ("Same results") says where it was used. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "empc/empc.h"

/* The whole file at `path` into a buffer the caller frees; NULL on failure. */
static unsigned char* read_all(const char* path, long* size) {
  unsigned char* buf = NULL;
  FILE* f = fopen(path, "rb");
  if (f == NULL) return NULL;
  if (fseek(f, 0, SEEK_END) == 0 && (*size = ftell(f)) > 0 && fseek(f, 0, SEEK_SET) == 0) {
    buf = malloc((size_t)*size);
    if (buf != NULL && fread(buf, 1, (size_t)*size, f) != (size_t)*size) {
      free(buf);
      buf = NULL;
    }
  }
  fclose(f);
  return buf;
}

int main(int argc, char** argv) {
  long nb = 0, ns = 0, k, n;
  unsigned char *blob, *seq;
  double u0[2];
  empc_ctrl c;
  FILE* out;
  if (argc != 4) {
    fprintf(stderr, "usage: %s BLOB SEQUENCE.bin OUT\n", argv[0]);
    return 2;
  }
  blob = read_all(argv[1], &nb);
  seq = read_all(argv[2], &ns);
  if (blob == NULL || seq == NULL || ns < (long)sizeof u0 ||
      (ns - (long)sizeof u0) % (long)sizeof(empc_inputs) != 0) {
    fprintf(stderr, "%s: cannot read the blob or the sequence\n", argv[0]);
    return 1;
  }
  if (empc_init(&c, blob, (size_t)nb) != EMPC_OK) {
    fprintf(stderr, "%s: %s: the runtime rejected the blob\n", argv[0], argv[1]);
    return 1;
  }
  memcpy(u0, seq, sizeof u0);
  n = (ns - (long)sizeof u0) / (long)sizeof(empc_inputs);
  empc_reset_to(&c, u0[0], u0[1]);
  out = fopen(argv[3], "wb");
  if (out == NULL) return 1;
  for (k = 0; k < n; ++k) {
    empc_inputs in;
    empc_outputs o;
    memcpy(&in, seq + sizeof u0 + (size_t)k * sizeof in, sizeof in);
    empc_step(&c, &in, &o);
    fwrite(&o, sizeof o, 1, out);
  }
  fclose(out);
  free(blob);
  free(seq);
  printf("%ld steps\n", n);
  return 0;
}
