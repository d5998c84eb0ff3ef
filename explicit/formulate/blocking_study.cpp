#include "explicit/formulate/blocking_study.hpp"

#include <chrono>
#include <optional>

#include "explicit/formulate/online_mpc.hpp"

namespace empc::expl {

namespace {

std::string join(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

BlockingStudyRow run_design(const PointModel& model, const MpcDesign& design,
                            const PointLoopScenario& sc, bool ff_mpc) {
  OnlineMpc fb(MpcKind::Fb, model, design);
  std::optional<OnlineMpc> ff;
  if (ff_mpc) ff.emplace(MpcKind::Ff, model, design);
  double fb_seconds = 0;
  long fb_solves = 0;
  const FirstMoveLaw fb_law = [&](const Eigen::VectorXd& theta, Eigen::Vector2d& move) {
    const auto t0 = std::chrono::steady_clock::now();
    const OnlineStep s = fb.solve(theta);
    fb_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++fb_solves;
    move = s.move;
    return s.ok();
  };
  FirstMoveLaw ff_law;
  if (ff)
    ff_law = [&](const Eigen::VectorXd& theta, Eigen::Vector2d& move) {
      const OnlineStep s = ff->solve(theta);
      move = s.move;
      return s.ok();
    };
  const PointLoopResult res = run_point_loop(model, model, fb_law, ff_law, sc);
  BlockingStudyRow row;
  row.design = design;
  row.label = design_label(design);
  row.n = fb.condensed().problem.n();
  row.m = fb.condensed().problem.m();
  row.tracking_cost = res.tracking_cost;
  row.failures = res.failures;
  row.fb_solve_us = fb_solves ? 1e6 * fb_seconds / static_cast<double>(fb_solves) : 0.0;
  return row;
}

}  // namespace

std::string design_label(const MpcDesign& d) {
  const std::vector<int> steps = constrained_steps(d);
  const std::string blocks =
      d.blocking.lengths.empty() ? std::to_string(d.N) + " free moves" : join(d.blocking.lengths);
  return "blocks " + blocks + " / steps " + (d.constrained_steps.empty() ? "all" : join(steps));
}

std::vector<BlockingStudyRow> blocking_study(const PointModel& model,
                                             const std::vector<MpcDesign>& designs,
                                             const PointLoopScenario& sc, bool ff_mpc) {
  std::vector<BlockingStudyRow> rows;
  rows.push_back(run_design(model, MpcDesign::unblocked(model.design.N), sc, ff_mpc));
  for (const MpcDesign& d : designs) rows.push_back(run_design(model, d, sc, ff_mpc));
  const double ref = rows.front().tracking_cost;
  for (BlockingStudyRow& r : rows) r.relative_cost = ref > 0 ? r.tracking_cost / ref - 1.0 : 0.0;
  return rows;
}

}  // namespace empc::expl
