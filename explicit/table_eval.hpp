#pragma once
// The controller table evaluated in C++, step by step, with the runtime's semantics
// (docs/blob.md): the reference the C runtime is tested against, and the explicit controller the
// simulation can run without a blob. Works on the ControllerTable itself (its trees as built,
// not the blob's breadth-first copies).
#include <Eigen/Dense>
#include <cstdint>

#include "explicit/controller_table.hpp"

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

class TableController {
 public:
  explicit TableController(const ControllerTable& table);
  void reset();
  void reset_to(const Eigen::Vector2d& u);
  TableStepOutput step(const TableStepInput& in);

 private:
  const ControllerTable& t_;
  bool have_prev_ = false;
  int last_mode_ = -1;
  Eigen::Vector2d x_prev_, u_prev_, u_ff_prev_, x_ff_;
};

}  // namespace empc::expl
