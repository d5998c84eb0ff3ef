#pragma once
// The controller side of the closed loop: one interface, three implementations.
//   explicit          the C runtime (empc_init / empc_step) on a controller blob;
//   online            the runtime's same step (empc_step_with, explicit/verify/table_eval.hpp) with
//                     every corner's law solved as a QP with the explicit build's design (move
//                     blocking): equal to explicit up to the solver's accuracy and the blob's
//                     scalar type;
//   online-unblocked  as online with the paper's design, N = 50 free moves.
// Units are the model's (docs/conventions.md): p_im in bar, x_egr a fraction, u in percent.
#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tools/sim/online_grid.hpp"

namespace empc::sim {

enum class Scheme { Fb, LutFf, MpcFf };  // the runtime's EMPC_MODE_* order
enum class Impl { Explicit, Online, OnlineUnblocked };

// "fb", "lut-ff", "mpc-ff" / "explicit", "online", "online-unblocked"; InputError naming
// `where` otherwise.
Scheme parse_scheme(const std::string& name, const std::string& where);
Impl parse_impl(const std::string& name, const std::string& where);
const char* scheme_name(Scheme s);
const char* scheme_title(Scheme s);  // "FB MPC only", "LUT FF + FB MPC", "FF MPC + FB MPC"
const char* impl_name(Impl i);

// Status bit of the simulation above the runtime's EMPC_F_* bits: an online QP did not solve
// (its corner's move was taken as 0).
constexpr std::uint32_t kSimQpFailed = 0x10000u;

struct ControlInput {
  Eigen::Vector2d x, r;  // measured, set-point
  double speed_rpm = 0, fuel_mg = 0;
};

struct ControlOutput {
  Eigen::Vector2d u, u_ff;
  std::uint32_t flags = 0;  // EMPC_F_* | kSimQpFailed
};

class LoopController {
 public:
  virtual ~LoopController() = default;
  // Forgets the step state; the previous command is `u` (the actuators' position: bumpless).
  virtual void reset_to(const Eigen::Vector2d& u) = 0;
  virtual ControlOutput step(const ControlInput& in, Scheme scheme) = 0;
};

// The C runtime on `blob` (kept by the controller). InputError naming `source` when empc_init
// rejects it.
std::unique_ptr<LoopController> make_explicit_controller(std::vector<std::uint8_t> blob,
                                                         const std::string& source);
// The blob file's bytes; InputError naming the file when it cannot be read or is not a blob.
std::vector<std::uint8_t> read_blob_file(const std::string& path);

// Online (Impl::Online or OnlineUnblocked) on `grid`, which must outlive the controller.
std::unique_ptr<LoopController> make_online_controller(const OnlineGrid& grid, Impl impl);

}  // namespace empc::sim
