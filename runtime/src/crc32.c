#include "empc/crc32.h"

uint32_t empc_crc32(uint32_t crc, const void* data, size_t len) {
  const unsigned char* p = (const unsigned char*)data;
  size_t i;
  int bit;
  crc = ~crc;
  for (i = 0; i < len; ++i) {
    crc ^= p[i];
    for (bit = 0; bit < 8; ++bit) {
      /* branch-free: subtract the low bit to get an all-ones mask when it is set */
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}
