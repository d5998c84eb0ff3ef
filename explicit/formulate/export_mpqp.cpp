#include "explicit/formulate/export_mpqp.hpp"

#include <cctype>

#include "explicit/formulate/mpc_mpqp.hpp"

namespace empc::expl {

std::string file_stem(const std::string& name) {
  std::string s = name;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
  return s.empty() ? "point" : s;
}

std::vector<std::filesystem::path> export_point_mpqps(const PointModel& model,
                                                      const std::filesystem::path& dir,
                                                      std::string stem) {
  if (stem.empty()) stem = file_stem(model.name);
  // Build both before writing either, so a bad point leaves no half export behind.
  const CondensedMpc fb = build_fb_mpqp(model), ff = build_ff_mpqp(model);
  std::vector<std::filesystem::path> paths{dir / (stem + "_fb.json"), dir / (stem + "_ff.json")};
  mpqp::save_problem(fb.problem, paths[0]);
  mpqp::save_problem(ff.problem, paths[1]);
  return paths;
}

}  // namespace empc::expl
