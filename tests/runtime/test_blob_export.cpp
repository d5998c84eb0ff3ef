// The C array and Intel HEX exports carry exactly the blob's bytes.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "explicit/blob/blob_export.hpp"
#include "explicit/synthetic/synthetic_table.hpp"
#include "runtime_fixture.hpp"

namespace empc::test {
namespace {

std::vector<std::uint8_t> blob() {
  expl::SyntheticTableSpec spec;
  spec.depth = 3;
  return expl::write_blob(expl::synthetic_table(spec), expl::BlobScalar::Float32);
}

// An independent Intel HEX reader: checks every record's checksum and rebuilds memory.
std::map<std::uint32_t, std::uint8_t> parse_hex(const std::string& text, int* ext_records) {
  std::map<std::uint32_t, std::uint8_t> mem;
  std::istringstream lines(text);
  std::string line;
  std::uint32_t upper = 0;
  bool eof = false;
  *ext_records = 0;
  while (std::getline(lines, line)) {
    EXPECT_FALSE(eof) << "data after the end-of-file record";
    EXPECT_EQ(line[0], ':');
    std::vector<unsigned> bytes;
    for (std::size_t i = 1; i + 1 < line.size(); i += 2) {
      bytes.push_back(static_cast<unsigned>(std::stoul(line.substr(i, 2), nullptr, 16)));
    }
    unsigned sum = 0;
    for (unsigned b : bytes) sum += b;
    EXPECT_EQ(sum % 256, 0u) << line;
    const unsigned n = bytes[0], address = bytes[1] << 8 | bytes[2], type = bytes[3];
    EXPECT_EQ(bytes.size(), n + 5) << line;
    if (type == 0) {
      for (unsigned i = 0; i < n; ++i)
        mem[(upper << 16) + address + i] = std::uint8_t(bytes[4 + i]);
    } else if (type == 4) {
      upper = bytes[4] << 8 | bytes[5];
      ++*ext_records;
    } else if (type == 1) {
      eof = true;
    } else {
      ADD_FAILURE() << "record type " << type;
    }
  }
  EXPECT_TRUE(eof);
  return mem;
}

TEST(BlobExport, IntelHexRoundTripsAcrossA64KBoundary) {
  const std::vector<std::uint8_t> b = blob();
  const std::uint32_t base = 0x0800FF00u;  // the blob crosses into the next 64 KB page
  int ext = 0;
  const auto mem = parse_hex(expl::blob_intel_hex(b, base), &ext);
  ASSERT_EQ(mem.size(), b.size());
  EXPECT_EQ(ext, 2);
  for (std::size_t i = 0; i < b.size(); ++i) EXPECT_EQ(mem.at(base + std::uint32_t(i)), b[i]) << i;
  EXPECT_THROW(expl::blob_intel_hex(b, 0xFFFFFFF0u), empc::InputError);
}

TEST(BlobExport, CArraysHoldTheBytesAndFilesAreWritten) {
  const std::vector<std::uint8_t> b = blob();
  const auto dir = std::filesystem::temp_directory_path() / "empc_test_blob_export";
  std::filesystem::remove_all(dir);
  expl::export_blob_c(dir / "ctrl-grid", b);
  expl::export_blob_hex(dir / "ctrl.hex", b);
  expl::write_blob_file(dir / "ctrl.blob", b);
  const std::string h = read_file(dir / "ctrl-grid.h"), c = read_file(dir / "ctrl-grid.c");
  EXPECT_NE(h.find("extern const unsigned char ctrl_grid[];"), std::string::npos);
  EXPECT_NE(h.find("extern const size_t ctrl_grid_size;"), std::string::npos);
  EXPECT_NE(c.find("#include \"ctrl-grid.h\""), std::string::npos);
  EXPECT_NE(c.find("ctrl_grid_size = " + std::to_string(b.size()) + "u;"), std::string::npos);
  std::vector<std::uint8_t> parsed;
  const std::string body = c.substr(c.find('{'), c.find('}') - c.find('{'));
  const std::regex byte("0x([0-9A-F]{2})");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), byte); it != std::sregex_iterator();
       ++it) {
    parsed.push_back(std::uint8_t(std::stoul((*it)[1].str(), nullptr, 16)));
  }
  EXPECT_EQ(parsed, b);
  const std::string bin = read_file(dir / "ctrl.blob");
  EXPECT_EQ(std::vector<std::uint8_t>(bin.begin(), bin.end()), b);
  int ext = 0;
  EXPECT_EQ(parse_hex(read_file(dir / "ctrl.hex"), &ext).size(), b.size());
  EXPECT_THROW(expl::blob_c_header("9lives"), empc::InputError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace empc::test
