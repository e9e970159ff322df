#include "cli/run_summary.hpp"

#include <cstdio>

namespace probedeform {

std::string format_rate(double per_second) {
  char text[32];
  if (per_second >= 1e9) std::snprintf(text, sizeof text, "%.2fG", per_second / 1e9);
  else if (per_second >= 1e6) std::snprintf(text, sizeof text, "%.2fM", per_second / 1e6);
  else if (per_second >= 1e3) std::snprintf(text, sizeof text, "%.2fk", per_second / 1e3);
  else std::snprintf(text, sizeof text, "%.0f", per_second);
  return text;
}

RunSummary::RunSummary(std::string verb) : verb_(std::move(verb)), start_(std::chrono::steady_clock::now()) {}

void RunSummary::add_frame(std::size_t points) {
  points_ += points;
  ++frames_;
}

std::string RunSummary::line() const {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char text[160];
  std::snprintf(text, sizeof text, "probedeform: %s %zu points, %zu frame%s, %.3f s, %s points/s",
                verb_.c_str(), points_, frames_, frames_ == 1 ? "" : "s", seconds,
                format_rate(seconds > 0 ? static_cast<double>(points_) / seconds : 0.0).c_str());
  return text;
}

Progress::Progress(std::ostream& out, bool enabled, std::size_t frames)
    : out_(out), enabled_(enabled), frames_(frames) {}

void Progress::start_frame(double frame, std::size_t points) {
  ++frame_index_;
  frame_ = frame;
  points_ = points;
  done_ = 0;
  draw();
}

void Progress::advance(std::size_t points) {
  done_ += points;
  draw();
}

void Progress::draw() {
  if (!enabled_) return;
  constexpr int kWidth = 30;
  const double fraction = points_ ? static_cast<double>(done_) / static_cast<double>(points_) : 1.0;
  const int filled = static_cast<int>(fraction * kWidth);
  char text[128];
  std::snprintf(text, sizeof text, "\rframe %g (%zu/%zu) [%-*s] %3d%%", frame_, frame_index_, frames_, kWidth,
                std::string(static_cast<std::size_t>(filled), '#').c_str(), static_cast<int>(fraction * 100));
  out_ << text << std::flush;
}

void Progress::finish() {
  if (enabled_) out_ << "\r\033[K" << std::flush;
}

}  // namespace probedeform
