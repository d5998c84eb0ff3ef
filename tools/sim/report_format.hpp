#pragma once
// Numbers in the simulation reports (Markdown tables): printf-formatted, "n/a" where a metric is
// undefined (NaN, e.g. a ratio against a zero reference), so a table never shows "nan".
#include <cmath>
#include <cstdio>
#include <string>

namespace empc::sim {

inline std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace empc::sim
