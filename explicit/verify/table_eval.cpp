#include "explicit/verify/table_eval.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <string>

#include "common/error.hpp"
#include "empc/blob_format.h"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/locate/tree_eval.hpp"

namespace empc::expl {

namespace {

// theta clamped onto c's box; NaN (from overflowing inputs) goes to the lower bound, as in the
// runtime. *moved says whether anything changed.
Eigen::VectorXd clamp_onto_box(const ExplicitController& c, const Eigen::VectorXd& theta,
                               bool* moved) {
  *moved = false;
  Eigen::VectorXd inside = theta;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (!(theta[i] >= c.theta_lb[i])) {
      inside[i] = c.theta_lb[i];
      *moved = true;
    } else if (theta[i] > c.theta_ub[i]) {
      inside[i] = c.theta_ub[i];
      *moved = true;
    }
  }
  return inside;
}

}  // namespace

Eigen::Vector2d evaluate_explicit(const ExplicitController& c, Eigen::VectorXd theta, bool* clamped,
                                  int* levels) {
  bool moved = false;
  const Eigen::VectorXd inside = clamp_onto_box(c, theta, &moved);
  if (clamped) *clamped = moved;
  // One descent for the C++ side: tree_eval's (the runtime's rules in C++).
  TreeLookup hit;
  try {
    hit = locate(c, inside);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("explicit controller: tree: ") + e.what());
  }
  if (levels) *levels += hit.depth;
  return evaluate_leaf(c, hit, inside);
}

void TableLaws::moves(MpcKind kind, const Corners& corners, CornerMoves& move,
                      CornerLevels& levels) {
  for (std::size_t n = 0; n < corners.size(); ++n) {
    const GridNodeTables& g = t_.nodes.at(corners[n].node);
    const std::vector<ExplicitController>& set = kind == MpcKind::Fb ? g.fb : g.ff;
    // a node with one variant serves both slots, as the blob stores it twice
    const ExplicitController& c = set.at(std::min(corners[n].variant, set.size() - 1));
    int descended = 0;
    move[n] = evaluate_explicit(c, corners[n].theta_vector(), nullptr, &descended);
    levels[n] = static_cast<std::uint32_t>(descended);
  }
}

namespace {

// The C side of step_with_laws: the runtime's corners handed to the C++ law, and whatever it
// throws kept to be rethrown once the runtime has returned (it must not cross C frames).
struct LawCall {
  CornerLaws* laws;
  std::exception_ptr error;
};

int call_laws(void* ctx, std::uint32_t kind, const empc_corner corner[4], double move[4][2],
              std::uint32_t levels[4]) {
  LawCall& call = *static_cast<LawCall*>(ctx);
  try {
    const int p = kind == 0 ? EMPC_P_FB : EMPC_P_FF;
    Corners q;
    CornerMoves m;
    CornerLevels lv{};
    for (std::size_t n = 0; n < q.size(); ++n) {
      q[n] = CornerQuery{corner[n].node, corner[n].variant, corner[n].weight, corner[n].theta, p};
      m[n].setZero();
    }
    call.laws->moves(kind == 0 ? MpcKind::Fb : MpcKind::Ff, q, m, lv);
    for (std::size_t n = 0; n < q.size(); ++n) {
      move[n][0] = m[n][0];
      move[n][1] = m[n][1];
      levels[n] = lv[n];
    }
    return 0;
  } catch (...) {
    call.error = std::current_exception();
    return 1;
  }
}

// `t` with a one-leaf tree and a zero law for every controller that has no tree: the blob needs
// a tree, and under an outside law the step never reads it. *complete: no stand-in was needed.
ControllerTable with_stand_ins(ControllerTable t, bool* complete) {
  *complete = true;
  for (GridNodeTables& g : t.nodes) {
    for (std::vector<ExplicitController>* set : {&g.fb, &g.ff}) {
      for (ExplicitController& c : *set) {
        if (!c.nodes.empty()) continue;
        *complete = false;
        c.nodes.assign(1, TreeNode{});
        c.nodes[0].law = 0;
        c.laws.assign(1, ExplicitLaw{Eigen::MatrixXd::Zero(2, c.p()), Eigen::Vector2d::Zero()});
      }
    }
  }
  return t;
}

}  // namespace

empc_status step_with_laws(empc_ctrl& c, const empc_inputs& in, empc_outputs& out,
                           CornerLaws& laws) {
  LawCall call{&laws, nullptr};
  const empc_status s = empc_step_with(&c, &in, &out, call_laws, &call);
  if (call.error) std::rethrow_exception(call.error);
  return s;
}

TableController::TableController(const ControllerTable& table, CornerLaws* laws)
    : own_(table), laws_(laws ? laws : &own_) {
  bool complete = false;
  blob_ = write_blob(with_stand_ins(table, &complete), BlobScalar::Float64);
  if (!complete && !laws)
    throw std::invalid_argument("TableController: a table without trees needs corner laws");
  const empc_status s = empc_init(&c_, blob_.data(), blob_.size());
  if (s != EMPC_OK)  // write_blob checks everything empc_init does
    throw std::logic_error(std::string("TableController: empc_init: ") + empc_status_name(s));
}

void TableController::reset() {
  empc_reset(&c_);
}

void TableController::reset_to(const Eigen::Vector2d& u) {
  empc_reset_to(&c_, u[0], u[1]);
}

TableStepOutput TableController::step(const TableStepInput& in) {
  const empc_inputs i{
      in.x[0], in.x[1], in.speed_rpm, in.fuel_mg, in.r[0], in.r[1], static_cast<int>(in.mode)};
  empc_outputs o;
  const empc_status s = step_with_laws(c_, i, o, *laws_);
  if (s != EMPC_OK) throw std::logic_error(std::string("empc_step_with: ") + empc_status_name(s));
  TableStepOutput out;
  out.u = Eigen::Vector2d(o.u_egr, o.u_vgt);
  out.u_ff = Eigen::Vector2d(o.u_ff[0], o.u_ff[1]);
  out.du0 = Eigen::Vector2d(o.du0[0], o.du0[1]);
  out.flags = o.flags;
  out.levels = static_cast<int>(o.levels);
  return out;
}

}  // namespace empc::expl
