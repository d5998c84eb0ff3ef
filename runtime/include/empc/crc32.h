#ifndef EMPC_CRC32_H
#define EMPC_CRC32_H
/* CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), the check
 * value of "123456789" is 0xCBF43926. Bitwise, table-free: the blob is checked once at init, so
 * the 1 KB table would cost flash for no run-time gain. */
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* CRC of `len` bytes continuing from `crc` (pass 0 to start). */
uint32_t empc_crc32(uint32_t crc, const void* data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* EMPC_CRC32_H */
