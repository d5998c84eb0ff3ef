/* Proves at run time that empc_init, empc_reset and empc_step allocate nothing: this program is
 * linked with -Wl,--wrap for malloc, calloc, realloc and free, so every call to them from code
 * linked into it (this file and the runtime library) lands in the counters below. It first shows
 * the wrapping is live (its own malloc is counted), then runs init and steps in every mode, with
 * bad inputs too, and fails if anything was counted. Usage: no_heap blob_file */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "empc/empc.h"

static unsigned long calls;

void* __real_malloc(size_t n);
void* __real_calloc(size_t n, size_t m);
void* __real_realloc(void* p, size_t n);
void __real_free(void* p);

void* __wrap_malloc(size_t n) {
  ++calls;
  return __real_malloc(n);
}
void* __wrap_calloc(size_t n, size_t m) {
  ++calls;
  return __real_calloc(n, m);
}
void* __wrap_realloc(void* p, size_t n) {
  ++calls;
  return __real_realloc(p, n);
}
void __wrap_free(void* p) {
  ++calls;
  __real_free(p);
}

static unsigned char blob[1u << 20];

int main(int argc, char** argv) {
  empc_ctrl c;
  empc_outputs out;
  size_t len;
  int k;
  FILE* f;
  void* volatile probe; /* volatile: the compiler may not drop the malloc/free pair */
  const unsigned long long nan_bits = 0x7FF8000000000000ull;
  double nan;
  memcpy(&nan, &nan_bits, sizeof nan);
  if (argc != 2 || (f = fopen(argv[1], "rb")) == NULL) {
    fprintf(stderr, "usage: no_heap blob_file (readable)\n");
    return 2;
  }
  len = fread(blob, 1, sizeof blob, f);
  fclose(f);

  probe = malloc(16);
  free(probe);
  if (calls != 2) {
    fprintf(stderr, "no_heap: the malloc wrapper is not active (%lu calls)\n", calls);
    return 1;
  }
  calls = 0;
  if (empc_init(&c, blob, len) != EMPC_OK) {
    fprintf(stderr, "no_heap: %s was rejected\n", argv[1]);
    return 1;
  }
  for (k = 0; k < 3000; ++k) {
    empc_inputs in;
    in.p_im = 1.0 + 0.001 * (k % 1000);
    in.x_egr = 0.1 + 0.0002 * (k % 900);
    in.speed = 700.0 + (k % 2300);
    in.fuel = (k * 7) % 220;
    in.r_p_im = 1.5;
    in.r_x_egr = 0.2;
    in.mode = k % 3;
    if (k % 97 == 0) in.fuel = nan;
    if (empc_step(&c, &in, &out) != EMPC_OK) {
      fprintf(stderr, "no_heap: step %d failed\n", k);
      return 1;
    }
    if (k % 500 == 0) empc_reset(&c);
  }
  if (calls != 0) {
    fprintf(stderr, "no_heap: the runtime called the allocator %lu times\n", calls);
    return 1;
  }
  printf("no_heap: init and 3000 steps, 0 allocator calls\n");
  return 0;
}
