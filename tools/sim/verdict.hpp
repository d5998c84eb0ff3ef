#pragma once
// The control-quality verdict (issue 16, item 4): the explicit controllers' WHTC study, in float64
// and float32, against the unblocked online MPC (N = 50 free moves) with weights tuned by the same
// method on the same training set, in one table with the goals:
//   FB only within 10 % of the reference's FB only on e_p_im and e_x_egr;
//   LUT FF + FB at least -10 % / -19 % against FB only, FF MPC + FB at least -16 % / -29 % and
//     better than LUT FF on both (the paper's gains);
//   each scheme's EGR and VGT travel at most 1.5 times the reference scheme's;
//   at most 30 s below the smoke limit.
// Inputs are the `study_<scenario>.json` files that `empc study` writes.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace empc::sim {

inline constexpr double kGoalFbWithinPct = 10;
inline constexpr double kGoalLutGainP = -10, kGoalLutGainX = -19;
inline constexpr double kGoalMpcGainP = -16, kGoalMpcGainX = -29;
inline constexpr double kGoalTravelRatio = 1.5;
inline constexpr double kGoalSmoke_s = 30;

struct VerdictInput {
  std::string label;     // "explicit float64", ...
  nlohmann::json study;  // the study's JSON
  std::string source;    // file, for errors
};

struct GoalCheck {
  std::string label, goal, measured;
  bool met = false;
};

struct Verdict {
  std::vector<GoalCheck> checks;
  std::string table;  // Markdown: every scheme of every input, and the goals
  bool all_met() const;
  nlohmann::json to_json() const;
};

// `candidates`: the explicit studies; `reference`: the unblocked online study. InputError naming
// the file and key when a study lacks a scheme or a figure.
Verdict make_verdict(const std::vector<VerdictInput>& candidates, const VerdictInput& reference);

}  // namespace empc::sim
