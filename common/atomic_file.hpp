#pragma once
// Writing results so that nothing is ever half-written: the bytes go to a temporary file beside the
// target, which is flushed and then renamed over it. A crash or an error leaves the old file
// intact.
#include <filesystem>
#include <string_view>

namespace empc {

// Writes `bytes` to `path` atomically. Creates missing parent folders. Throws InputError naming the
// path on any failure (the temporary file is removed).
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file; throws InputError naming the path when it cannot be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace empc
