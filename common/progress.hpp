#pragma once
// Progress lines on stderr for long work: "<label>: 12/99 points, 5431 regions, 0:12 elapsed,
// ~0:40 left". Thread-safe; lines are throttled (at most a few per second) and the last one is
// always printed. Quiet mode (for tests, or --quiet) prints nothing.
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace empc {

class Progress {
 public:
  Progress(std::string label, long total, std::string unit, bool quiet = false);
  ~Progress();

  // One more unit done; `note` is appended to the line (e.g. "5431 regions").
  void tick(const std::string& note = "");
  // Work done so far without finishing a unit (e.g. regions found inside one problem).
  void note(const std::string& note);
  void finish(const std::string& note = "");

  double elapsed_seconds() const;
  static std::string format_duration(double seconds);

 private:
  void print(bool force);

  std::string label_, unit_, note_;
  long total_;
  std::atomic<long> done_{0};
  bool quiet_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_print_;
  std::mutex mutex_;
};

}  // namespace empc
