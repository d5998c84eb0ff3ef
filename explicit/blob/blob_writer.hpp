#pragma once
// ControllerTable -> controller blob (runtime/include/empc/blob_format.h, docs/blob.md). The
// writer checks everything the runtime will check, so a table it accepts is a blob the runtime
// accepts; it reorders every tree breadth-first, deduplicates hyperplanes and laws per controller
// and identical controllers across the grid.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "explicit/controller_table.hpp"

namespace empc::expl {

enum class BlobScalar { Float64, Float32 };

// "float64" or "float32"; throws InputError otherwise (`where` names the option or key).
BlobScalar parse_blob_scalar(const std::string& name, const std::string& where);
const char* blob_scalar_name(BlobScalar s);

// What went into a blob, for reports.
struct BlobStats {
  std::size_t bytes = 0, scalar_bytes = 0, word_bytes = 0;
  int controllers = 0;         // distinct controllers stored
  int controllers_shared = 0;  // grid slots that reused an identical controller
  int tree_nodes = 0;          // splits and leaves, as the trees were built
  int splits = 0;              // split records stored (the nodes with a hyperplane)
  int hyperplanes = 0, laws = 0;
  int hyperplanes_deduped = 0;  // splits that reused a hyperplane of their controller
  int max_depth = 0;
  int lattices = 0, lattice_words = 0;  // lattice records stored (per controller, deduplicated)
  int max_lattice_laws = 0, max_lattice_terms = 0;  // the header's bounds (0 without lattices)
  // Sizes of one record, in bytes, at the blob's scalar type.
  std::size_t split_bytes = 0, hyperplane_fb_bytes = 0, hyperplane_ff_bytes = 0;
  std::size_t law_fb_bytes = 0, law_ff_bytes = 0;
};

// One controller as the blob stores it (its box, deduplicated hyperplanes and laws, split
// records and controller record; shared controllers and the grid's tables not counted).
struct ControllerBlobSize {
  std::size_t bytes = 0;
  int splits = 0, hyperplanes = 0, laws = 0, depth = 0;
  int lattices = 0, lattice_words = 0, max_lattice_laws = 0, max_lattice_terms = 0;
};
// `p` is the controller's parameter dimension (EMPC_P_FB or EMPC_P_FF). Throws InputError as
// write_blob does.
ControllerBlobSize controller_blob_size(const ExplicitController& controller, int p,
                                        BlobScalar scalar);

// Serializes `table`. Throws InputError naming the grid node, controller and tree node (or
// lattice) when an index is out of range, a tree is cyclic or deeper than the runtime allows, a
// lattice has too many laws or masks or a mask names no law or one it does not hold, a dimension
// is wrong or a number is not finite (also after rounding to float32).
std::vector<std::uint8_t> write_blob(const ControllerTable& table, BlobScalar scalar,
                                     BlobStats* stats = nullptr);

}  // namespace empc::expl
