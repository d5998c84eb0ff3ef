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

// Where the corner controllers' first moves come from. By default the table's own trees
// (evaluate_explicit); the closed-loop simulation plugs in the online QP on the same boxes, so
// that online and explicit share this one implementation of the step (clamping, variants, blend,
// combination, FF model). A plugged-in law is asked only for corners of weight > 0 and gets theta
// already clamped onto the controller's box.
class CornerLaws {
 public:
  virtual ~CornerLaws() = default;
  // du_0 of node `node`'s FB controller in slot `variant` (0 or 1), ut_0 of its FF controller.
  virtual Eigen::Vector2d fb(std::size_t node, std::size_t variant,
                             const Eigen::VectorXd& theta) = 0;
  virtual Eigen::Vector2d ff(std::size_t node, std::size_t variant,
                             const Eigen::VectorXd& theta) = 0;
};

class TableController {
 public:
  // `laws` (optional, not owned, must outlive this) replaces the tables' trees.
  explicit TableController(const ControllerTable& table, CornerLaws* laws = nullptr);
  void reset();
  void reset_to(const Eigen::Vector2d& u);
  TableStepOutput step(const TableStepInput& in);

 private:
  // Clamped first move of a corner: by the tree, or by laws_ (w > 0 only).
  Eigen::Vector2d corner_move(bool fb, std::size_t node, std::size_t slot,
                              const ExplicitController& c, const Eigen::VectorXd& theta, double w,
                              bool* clamped, int* levels);

  const ControllerTable& t_;
  CornerLaws* laws_ = nullptr;
  bool have_prev_ = false;
  int last_mode_ = -1;
  Eigen::Vector2d x_prev_, u_prev_, u_ff_prev_, x_ff_;
};

}  // namespace empc::expl
