#include <gtest/gtest.h>

#include <cstring>

#include "empc/crc32.h"

TEST(Crc32, StandardCheckValueAndIncremental) {
  const char* s = "123456789";
  EXPECT_EQ(empc_crc32(0, s, 9), 0xCBF43926u);
  // Continuing a CRC over a split buffer gives the same result as one pass.
  const uint32_t part = empc_crc32(0, s, 4);
  EXPECT_EQ(empc_crc32(part, s + 4, 5), 0xCBF43926u);
  EXPECT_EQ(empc_crc32(0, s, 0), 0u);
}

TEST(Crc32, DetectsEverySingleBitFlip) {
  unsigned char buf[64];
  for (int i = 0; i < 64; ++i) buf[i] = static_cast<unsigned char>(i * 37 + 11);
  const uint32_t ref = empc_crc32(0, buf, sizeof buf);
  for (int bit = 0; bit < 64 * 8; ++bit) {
    buf[bit / 8] ^= static_cast<unsigned char>(1u << (bit % 8));
    EXPECT_NE(empc_crc32(0, buf, sizeof buf), ref) << bit;
    buf[bit / 8] ^= static_cast<unsigned char>(1u << (bit % 8));
  }
}
