#pragma once
// The corner laws of the online controllers: each corner's FB (and FF) MPC solved as a QP at
// every step (explicit/formulate/online_mpc.hpp), plugged into the runtime's step through
// TableController (explicit/verify/table_eval.hpp) on an OnlineGrid's skeleton. The QPs are built
// on first use (a run visits few cells) and keep their own warm starts. With the explicit build's
// design the result is what the compiled controllers compute, to the solver's accuracy;
// MpcDesign::unblocked() gives the paper's N = 50 free moves.
#include <memory>
#include <optional>
#include <vector>

#include "explicit/formulate/online_mpc.hpp"
#include "explicit/verify/table_eval.hpp"
#include "tools/sim/online_grid.hpp"

namespace empc::sim {

class OnlineCornerLaws : public expl::CornerLaws {
 public:
  // `design` empty: each point model's own design (the explicit build's blocking).
  OnlineCornerLaws(const OnlineGrid& grid, std::optional<expl::MpcDesign> design = std::nullopt);

  // Each corner of weight > 0 solved at its theta; a corner of weight 0 counts nothing and is
  // not solved (move 0), so its warm start is not disturbed.
  void moves(expl::MpcKind kind, const expl::Corners& corners, expl::CornerMoves& move,
             expl::CornerLevels& levels) override;

  // QPs that did not end optimal (their move is taken as 0) since construction or the last
  // take_failures() call, and all QPs solved.
  long take_failures();
  long solves() const { return solves_; }
  void reset_warm_starts();

 private:
  expl::OnlineMpc& mpc(expl::MpcKind kind, std::size_t node, std::size_t slot);
  Eigen::Vector2d solve(expl::MpcKind kind, std::size_t node, std::size_t slot,
                        const Eigen::VectorXd& theta);

  const OnlineGrid& grid_;
  std::optional<expl::MpcDesign> design_;
  // [kind][node * 2 + slot]
  std::vector<std::unique_ptr<expl::OnlineMpc>> qp_[2];
  long failures_ = 0, solves_ = 0;
};

}  // namespace empc::sim
