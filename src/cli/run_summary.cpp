#include "cli/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace probedeform {

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kBarWidth = 30;
// A terminal redrawn more often than this only flickers.
constexpr double kRedrawSeconds = 0.1;

double rate(std::size_t points, double seconds) { return seconds > 0 ? static_cast<double>(points) / seconds : 0.0; }

}  // namespace

std::string format_rate(double per_second) {
  char text[32];
  if (per_second >= 1e9)
    std::snprintf(text, sizeof text, "%.2fG", per_second / 1e9);
  else if (per_second >= 1e6)
    std::snprintf(text, sizeof text, "%.2fM", per_second / 1e6);
  else if (per_second >= 1e3)
    std::snprintf(text, sizeof text, "%.2fk", per_second / 1e3);
  else
    std::snprintf(text, sizeof text, "%.0f", per_second);
  return text;
}

RunSummary::RunSummary(std::string verb) : verb_(std::move(verb)), start_(Clock::now()) {}

void RunSummary::add_frame(std::size_t points) {
  points_ += points;
  ++frames_;
}

double RunSummary::seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

std::string RunSummary::line() const {
  const double s = seconds();
  char text[160];
  std::snprintf(text, sizeof text, "probedeform: %s %zu points, %zu frame%s, %.3f s, %s points/s", verb_.c_str(),
                points_, frames_, frames_ == 1 ? "" : "s", s, format_rate(rate(points_, s)).c_str());
  return text;
}

std::string summary_json(const RunSummary& summary, const RunReport& report) {
  const double seconds = summary.seconds();
  nlohmann::json check = nullptr;
  if (report.check) {
    check = {{"passed", report.check->passed},
             {"largest_deviation", report.check->largest_deviation},
             {"tolerance", report.check->tolerance},
             {"compared", report.check->compared},
             {"reference", "cpu"},
             {"attributes", nlohmann::json::array()}};
    for (const AttributeDeviation& a : report.check->attributes) {
      // An infinite deviation (a value not finite in one of the two) is null in JSON.
      check["attributes"].push_back({{"name", a.attribute},
                                     {"measure", check_measure_unit(a.measure)},
                                     {"deviation", a.deviation},
                                     {"point", a.point}});
    }
  }
  nlohmann::json gpu = nullptr;
  if (report.gpu) {
    const gpu::GpuTimings& t = *report.gpu;
    gpu = {{"chunks", t.chunks},
           {"rest_uploads", t.rest_uploads},
           {"rest_kept", t.rest_kept},
           {"uniform_chunks", t.uniform_chunks},
           {"storage_chunks", t.storage_chunks()},
           {"texel_chunks", t.texel_chunks},
           {"upload_seconds", t.upload},
           {"dispatch_seconds", t.dispatch},
           {"download_seconds", t.download}};
  }
  const nlohmann::json object = {{"frames", summary.frames()},
                                 {"points", summary.points()},
                                 {"seconds", seconds},
                                 {"points_per_second", rate(summary.points(), seconds)},
                                 {"deformer", report.deformer},
                                 {"backend", report.backend},
                                 {"backend_description", report.backend_description},
                                 {"outputs", report.outputs},
                                 {"warnings", report.warnings},
                                 {"check", check},
                                 {"gpu", gpu}};
  // A file name need not be UTF-8: replace what is not, rather than fail after the work.
  return object.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string format_duration(double seconds) {
  const long long total = std::llround(std::max(0.0, seconds));
  char text[32];
  if (total >= 3600) {
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", total / 3600, total / 60 % 60, total % 60);
  } else {
    std::snprintf(text, sizeof text, "%lld:%02lld", total / 60, total % 60);
  }
  return text;
}

std::string progress_line(const ProgressState& state) {
  const double frames = static_cast<double>(std::max<std::size_t>(state.frames, 1));
  const double fraction = std::clamp(
      (static_cast<double>(state.frame_index) + std::clamp(state.frame_fraction, 0.0, 1.0)) / frames, 0.0, 1.0);
  const int filled = static_cast<int>(fraction * kBarWidth);
  const std::string bar = std::string(static_cast<std::size_t>(filled), '#') +
                          std::string(static_cast<std::size_t>(kBarWidth - filled), '-');
  // Scaled from the time so far once a part is done; before that, nothing to scale.
  const std::string eta = fraction > 0.0 && state.seconds > 0.0
                              ? format_duration(state.seconds * (1.0 - fraction) / fraction)
                              : std::string("--:--");
  char text[200];
  std::snprintf(text, sizeof text, "frame %g [%s] %zu/%zu frames  %3d%%  %s points/s  ETA %s", state.frame, bar.c_str(),
                state.frame_index, state.frames, static_cast<int>(fraction * 100),
                format_rate(rate(state.points_done, state.seconds)).c_str(), eta.c_str());
  return text;
}

Progress::Progress(std::ostream& out, bool enabled, std::size_t frames)
    : out_(out), enabled_(enabled), start_(Clock::now()), drawn_(start_) {
  state_.frames = frames;
}

void Progress::start_frame(double frame, std::size_t points) {
  if (started_) ++state_.frame_index;  // the frame before is done
  started_ = true;
  state_.frame = frame;
  frame_points_ = points;
  frame_done_ = 0;
  draw(true);
}

void Progress::advance(std::size_t points) {
  frame_done_ += points;
  state_.points_done += points;
  draw(false);
}

void Progress::draw(bool always) {
  if (!enabled_) return;
  const auto now = Clock::now();
  if (!always && std::chrono::duration<double>(now - drawn_).count() < kRedrawSeconds) return;
  drawn_ = now;
  state_.seconds = std::chrono::duration<double>(now - start_).count();
  state_.frame_fraction = frame_points_ ? static_cast<double>(frame_done_) / static_cast<double>(frame_points_) : 1.0;
  out_ << '\r' << progress_line(state_) << "\033[K" << std::flush;
}

void Progress::finish() {
  if (enabled_) out_ << "\r\033[K" << std::flush;
}

}  // namespace probedeform
