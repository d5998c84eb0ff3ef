#pragma once
// The runtime's step (runtime/src/step_rules.h, through empc_step_with) with the corner
// controllers' first moves supplied from C++: the one step, with only the corners' law in other
// hands. By default a ControllerTable's own trees (evaluate_explicit), the reference the blob's
// encoding is tested against (breadth-first trees, deduplicated records, float32 rounding); the
// closed-loop simulation plugs in the online QP on the same boxes (tools/sim/online_laws.hpp)
// and the runtime benchmark its online baselines, so explicit and online differ only in where a
// corner's law comes from.
#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <vector>

#include "empc/empc.h"
#include "explicit/controller_table.hpp"
#include "explicit/formulate/mpc_mpqp.hpp"

namespace empc::expl {

enum class FeedforwardMode { None = 0, Lut = 1, Mpc = 2 };  // the runtime's EMPC_MODE_* values

struct TableStepInput {
  Eigen::Vector2d x;  // measured [p_im bar, x_egr]
  Eigen::Vector2d r;  // set-points
  double speed_rpm = 0, fuel_mg = 0;
  FeedforwardMode mode = FeedforwardMode::None;
};

struct TableStepOutput {
  Eigen::Vector2d u, u_ff, du0;
  std::uint32_t flags = 0;  // the runtime's EMPC_F_* bits
  int levels = 0;           // tree levels descended
};

// Clamps theta onto c's box (sets *clamped), locates it in c's tree and returns K theta + k.
// Adds the levels descended to *levels. Throws InputError on a tree that does not end in a leaf.
Eigen::Vector2d evaluate_explicit(const ExplicitController& c, Eigen::VectorXd theta,
                                  bool* clamped = nullptr, int* levels = nullptr);

// One corner controller of the step's grid cell, as the runtime asks a law about it
// (empc_corner).
struct CornerQuery {
  std::size_t node = 0;           // grid node, row-major
  std::size_t variant = 0;        // the tuning slot the step chose (0 or 1)
  double weight = 0;              // bilinear weight; the four sum to 1
  const double* theta = nullptr;  // p entries, clamped onto the controller's box
  int p = 0;
  Eigen::Map<const Eigen::VectorXd> theta_vector() const { return {theta, p}; }
};
using Corners = std::array<CornerQuery, 4>;
using CornerMoves = std::array<Eigen::Vector2d, 4>;
using CornerLevels = std::array<std::uint32_t, 4>;

// Where the corner controllers' first moves come from.
class CornerLaws {
 public:
  virtual ~CornerLaws() = default;
  // The first moves of the cell's four corner controllers of `kind` (du_0 for FB, ut_0 for FF),
  // and the tree levels each took (they arrive 0; a law without a tree leaves them so). A law
  // may throw: the step then fails with the state untouched and step_with_laws rethrows.
  virtual void moves(MpcKind kind, const Corners& corners, CornerMoves& move,
                     CornerLevels& levels) = 0;
};

// A table's own trees as the corners' law (evaluate_explicit, levels counted).
class TableLaws : public CornerLaws {
 public:
  explicit TableLaws(const ControllerTable& table) : t_(table) {}
  void moves(MpcKind kind, const Corners& corners, CornerMoves& move,
             CornerLevels& levels) override;

 private:
  const ControllerTable& t_;
};

// empc_step_with on `c` with `laws` in the corners' place: the runtime's status, or what a law
// threw, rethrown (with `c` untouched).
empc_status step_with_laws(empc_ctrl& c, const empc_inputs& in, empc_outputs& out,
                           CornerLaws& laws);

// The runtime's step on a ControllerTable: the table as a float64 blob (its grid, node data and
// boxes exactly), stepped by empc_step_with with the corners' laws from `laws` (not owned, must
// outlive this) or, without, the table's own trees. A table without trees (an online skeleton,
// tools/sim/online_grid.hpp) needs `laws`: the blob then holds one-leaf stand-ins the step never
// reads.
class TableController {
 public:
  explicit TableController(const ControllerTable& table, CornerLaws* laws = nullptr);
  TableController(const TableController&) = delete;  // the runtime points into blob_
  TableController& operator=(const TableController&) = delete;
  void reset();
  void reset_to(const Eigen::Vector2d& u);
  TableStepOutput step(const TableStepInput& in);

 private:
  std::vector<std::uint8_t> blob_;
  empc_ctrl c_{};
  TableLaws own_;
  CornerLaws* laws_;
};

}  // namespace empc::expl
