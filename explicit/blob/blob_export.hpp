#pragma once
// The blob in the forms ECU tool chains take: the binary itself, a C source/header pair of const
// arrays (compiled into the ECU image) and Intel HEX (for flashing tools). Every file is written
// atomically.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace empc::expl {

// The C header declaring `symbol` (a C identifier) and `symbol`_size.
std::string blob_c_header(const std::string& symbol);
// The C source defining them; it includes `header_name`.
std::string blob_c_source(const std::vector<std::uint8_t>& blob, const std::string& symbol,
                          const std::string& header_name);
// Intel HEX (I32HEX): 16-byte data records from `base_address`, extended linear address
// records where the upper 16 address bits change, and the end-of-file record.
std::string blob_intel_hex(const std::vector<std::uint8_t>& blob, std::uint32_t base_address = 0);

void write_blob_file(const std::filesystem::path& path, const std::vector<std::uint8_t>& blob);
// Writes <stem>.h and <stem>.c; the symbol is the file name of stem (made a C identifier).
void export_blob_c(const std::filesystem::path& stem, const std::vector<std::uint8_t>& blob);
void export_blob_hex(const std::filesystem::path& path, const std::vector<std::uint8_t>& blob,
                     std::uint32_t base_address = 0);

}  // namespace empc::expl
