#include "tools/sim/loop_controller.hpp"

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "empc/empc.h"
#include "explicit/verify/table_eval.hpp"
#include "tools/sim/online_laws.hpp"

namespace empc::sim {

Scheme parse_scheme(const std::string& n, const std::string& where) {
  if (n == "fb") return Scheme::Fb;
  if (n == "lut-ff") return Scheme::LutFf;
  if (n == "mpc-ff") return Scheme::MpcFf;
  throw InputError(where + ": expected fb, lut-ff or mpc-ff, got '" + n + "'");
}

Impl parse_impl(const std::string& n, const std::string& where) {
  if (n == "explicit") return Impl::Explicit;
  if (n == "online") return Impl::Online;
  if (n == "online-unblocked") return Impl::OnlineUnblocked;
  throw InputError(where + ": expected explicit, online or online-unblocked, got '" + n + "'");
}

const char* scheme_name(Scheme s) {
  return s == Scheme::Fb ? "fb" : s == Scheme::LutFf ? "lut-ff" : "mpc-ff";
}
const char* scheme_title(Scheme s) {
  return s == Scheme::Fb      ? "FB MPC only"
         : s == Scheme::LutFf ? "LUT FF + FB MPC"
                              : "FF MPC + FB MPC";
}
const char* impl_name(Impl i) {
  return i == Impl::Explicit ? "explicit" : i == Impl::Online ? "online" : "online-unblocked";
}

namespace {

class RuntimeController : public LoopController {
 public:
  RuntimeController(std::vector<std::uint8_t> blob, const std::string& source)
      : blob_(std::move(blob)) {
    const empc_status s = empc_init(&c_, blob_.data(), blob_.size());
    if (s != EMPC_OK)
      throw InputError(
          source + ": expected a valid controller blob, the runtime says: " + empc_status_name(s));
  }
  void reset_to(const Eigen::Vector2d& u) override { empc_reset_to(&c_, u[0], u[1]); }
  ControlOutput step(const ControlInput& in, Scheme scheme) override {
    const empc_inputs i{
        in.x[0], in.x[1], in.speed_rpm, in.fuel_mg, in.r[0], in.r[1], static_cast<int>(scheme)};
    empc_outputs o;
    const empc_status s = empc_step(&c_, &i, &o);
    if (s != EMPC_OK) throw std::logic_error(std::string("empc_step: ") + empc_status_name(s));
    return {Eigen::Vector2d(o.u_egr, o.u_vgt), Eigen::Vector2d(o.u_ff[0], o.u_ff[1]), o.flags};
  }

 private:
  std::vector<std::uint8_t> blob_;  // the runtime reads it in place
  empc_ctrl c_{};
};

class OnlineController : public LoopController {
 public:
  OnlineController(const OnlineGrid& grid, Impl impl)
      : laws_(grid, impl == Impl::OnlineUnblocked
                        ? std::optional<expl::MpcDesign>(expl::MpcDesign::unblocked())
                        : std::nullopt),
        table_(grid.skeleton, &laws_) {}
  void reset_to(const Eigen::Vector2d& u) override {
    table_.reset_to(u);
    laws_.reset_warm_starts();
  }
  ControlOutput step(const ControlInput& in, Scheme scheme) override {
    expl::TableStepInput i;
    i.x = in.x;
    i.r = in.r;
    i.speed_rpm = in.speed_rpm;
    i.fuel_mg = in.fuel_mg;
    i.mode = static_cast<expl::FeedforwardMode>(static_cast<int>(scheme));
    const expl::TableStepOutput o = table_.step(i);
    ControlOutput out{o.u, o.u_ff, o.flags};
    if (laws_.take_failures() > 0) out.flags |= kSimQpFailed;
    return out;
  }

 private:
  OnlineCornerLaws laws_;
  expl::TableController table_;
};

}  // namespace

std::unique_ptr<LoopController> make_explicit_controller(std::vector<std::uint8_t> blob,
                                                         const std::string& source) {
  return std::make_unique<RuntimeController>(std::move(blob), source);
}

std::vector<std::uint8_t> read_blob_file(const std::string& path) {
  const std::string bytes = read_file(path);
  std::vector<std::uint8_t> b(bytes.begin(), bytes.end());
  empc_ctrl c;
  const empc_status s = empc_init(&c, b.data(), b.size());
  if (s != EMPC_OK)
    throw InputError(path + ": expected a controller blob (from empc compile), the runtime says: " +
                     empc_status_name(s));
  return b;
}

std::unique_ptr<LoopController> make_online_controller(const OnlineGrid& grid, Impl impl) {
  if (impl == Impl::Explicit)
    throw std::invalid_argument("make_online_controller: the explicit impl needs a blob");
  return std::make_unique<OnlineController>(grid, impl);
}

}  // namespace empc::sim
