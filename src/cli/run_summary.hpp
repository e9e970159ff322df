#pragma once
// The end-of-run summary line and the progress display of long runs (shared/spec/cli.md):
// progress on stderr only when it is a terminal; the summary always.
#include <chrono>
#include <cstddef>
#include <ostream>
#include <string>

namespace probedeform {

class RunSummary {
 public:
  explicit RunSummary(std::string verb);
  void add_frame(std::size_t points);
  // "probedeform: deformed 100000 points, 1 frame, 0.052 s, 1.92M points/s"
  std::string line() const;

 private:
  std::string verb_;
  std::chrono::steady_clock::time_point start_;
  std::size_t points_ = 0;
  std::size_t frames_ = 0;
};

class Progress {
 public:
  // Shows nothing unless `enabled` (stderr is a terminal).
  Progress(std::ostream& out, bool enabled, std::size_t frames);
  void start_frame(double frame, std::size_t points);
  void advance(std::size_t points);
  void finish();

 private:
  void draw();
  std::ostream& out_;
  bool enabled_;
  std::size_t frames_;
  std::size_t frame_index_ = 0;
  double frame_ = 0.0;
  std::size_t points_ = 0;
  std::size_t done_ = 0;
};

// Points per second with an SI suffix: "1.92M".
std::string format_rate(double per_second);

}  // namespace probedeform
