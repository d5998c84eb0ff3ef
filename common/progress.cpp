#include "common/progress.hpp"

#include <cmath>
#include <cstdio>

namespace empc {

using clock_type = std::chrono::steady_clock;

Progress::Progress(std::string label, long total, std::string unit, bool quiet)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), quiet_(quiet) {
  start_ = clock_type::now();
  last_print_ = start_ - std::chrono::seconds(10);
}

Progress::~Progress() {
  if (!finished_) finish();
}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(clock_type::now() - start_).count();
}

std::string Progress::format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

void Progress::tick(const std::string& note) {
  done_.fetch_add(1);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!note.empty()) note_ = note;
  print(false);
}

void Progress::note(const std::string& note) {
  std::lock_guard<std::mutex> lock(mutex_);
  note_ = note;
  print(false);
}

void Progress::finish(const std::string& note) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  if (!note.empty()) note_ = note;
  finished_ = true;
  print(true);
}

void Progress::print(bool force) {
  if (quiet_) return;
  const auto now = clock_type::now();
  if (!force && now - last_print_ < std::chrono::milliseconds(250)) return;
  last_print_ = now;
  const double el = elapsed_seconds();
  const long done = done_.load();
  std::string line = label_ + ": " + std::to_string(done);
  if (total_ > 0) line += "/" + std::to_string(total_);
  line += " " + unit_;
  if (!note_.empty()) line += ", " + note_;
  line += ", " + format_duration(el) + " elapsed";
  if (total_ > 0 && done > 0 && done < total_)
    line += ", ~" + format_duration(el / static_cast<double>(done) * (total_ - done)) + " left";
  std::fprintf(stderr, "%s\n", line.c_str());
}

}  // namespace empc
