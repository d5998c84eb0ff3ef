#pragma once
// What `empc compile` and `empc link` write once the table is complete: the blob, its C-array
// and Intel HEX exports, the manifest next to the blob (the design, the totals and the report per
// controller) and the printed summary. One function for both, so that a linked blob and its
// manifest are the one-shot compile's, byte for byte.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "explicit/compile_grid.hpp"
#include "tools/cli/app.hpp"
#include "tools/cli/compile_options.hpp"

namespace empc::cli {

struct BlobOutputArgs {
  std::string output = "controllers.blob";  // the blob; its manifest is manifest_path(output)
  std::string scalar = "float64";           // float64 or float32
  std::string c_stem, hex, report;          // empty: not written
};
void add_blob_output_options(CLI::App& cmd, BlobOutputArgs& a);

// The compile's default cache: empc-cache/ next to the blob.
std::filesystem::path default_cache_dir(const std::string& blob);

// `grid` is the grid file as given on the command line (the manifest records it), `cache` the
// cache directory holding every entry (verify reads the region centres there).
void write_compile_outputs(const std::string& grid, const BlobOutputArgs& a,
                           const std::filesystem::path& cache, const CompileSettings& design,
                           const expl::CompileResult& res, bool quiet, const Output& out);

}  // namespace empc::cli
