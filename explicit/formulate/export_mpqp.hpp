#pragma once
// `empc compile --export-mpqp DIR`: a point's two mpQPs as canonical JSON (mpqp/problem.hpp), so
// that any other mpQP tool can solve exactly the problems the explicit build solves.
#include <filesystem>
#include <string>
#include <vector>

#include "explicit/formulate/point_model.hpp"

namespace empc::expl {

// A file-name-safe stem for a point name: letters, digits, '-' and '.' kept, all else '_'.
std::string file_stem(const std::string& point_name);

// Builds the FB and FF mpQPs of the model's design and writes DIR/<stem>_fb.json and
// DIR/<stem>_ff.json atomically (stem defaults to file_stem(model.name)). Returns the paths.
// Throws InputError naming the point for a bad model, or the path when it cannot be written.
std::vector<std::filesystem::path> export_point_mpqps(const PointModel& model,
                                                      const std::filesystem::path& dir,
                                                      std::string stem = "");

}  // namespace empc::expl
