#pragma once
// The end of a run and its progress on the way (docs/cli.md): the summary line or, with
// --json, the summary as one JSON object; progress on stderr only when it is a terminal.
#include <chrono>
#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "gpu/gpu_deformer.hpp"
#include "pipeline/attribute_check.hpp"

namespace probedeform {

// What --check found: the largest deviation between `compared` and the cpu reference,
// relative to the input's bounding-box diagonal.
struct CheckResult {
  bool passed = false;
  double largest_deviation = 0.0;
  double tolerance = 0.0;
  std::string compared;  // the backend's description
  // Each deformed attribute's worst point against the reference, within `tolerance` too
  // (pipeline/attribute_check.hpp says each one's measure).
  std::vector<AttributeDeviation> attributes;
};

class RunSummary {
 public:
  explicit RunSummary(std::string verb);
  void add_frame(std::size_t points);
  std::size_t points() const { return points_; }
  std::size_t frames() const { return frames_; }
  double seconds() const;
  // "probedeform: deformed 100000 points, 1 frame, 0.052 s, 1.92M points/s"
  std::string line() const;

 private:
  std::string verb_;
  std::chrono::steady_clock::time_point start_;
  std::size_t points_ = 0;
  std::size_t frames_ = 0;
};

// What `deform --json` prints: the summary with what the run was done with.
struct RunReport {
  std::string deformer;             // "points" (a backend) or "mesh" (the mesh deformer)
  std::string backend;              // "vulkan", "simd" or "cpu"
  std::string backend_description;  // "simd (avx512, 2 threads)"
  std::vector<std::string> outputs;
  std::vector<std::string> warnings;  // each without its "probedeform: warning: "
  std::optional<CheckResult> check;
  std::optional<gpu::GpuTimings> gpu;  // the Vulkan backend's, over the run
};

// One JSON object, on one line (docs/cli.md lists its keys).
std::string summary_json(const RunSummary& summary, const RunReport& report);

// Where a run is, for the progress bar.
struct ProgressState {
  std::size_t frames = 1;       // in the run
  std::size_t frame_index = 0;  // of the frame being deformed, from 0
  double frame = 1.0;           // its number
  double frame_fraction = 0.0;  // of its points done, 0 to 1
  std::size_t points_done = 0;  // in the whole run
  double seconds = 0.0;         // since the run started
};

// "frame 12 [#########---------------------] 11/48 frames  24%  14.20M points/s  ETA 0:42":
// the bar covers the whole run; the ETA is the time so far scaled to what is left ("--:--"
// until there is something to scale).
std::string progress_line(const ProgressState& state);

// "0:42", "12:05", "1:02:03"
std::string format_duration(double seconds);

class Progress {
 public:
  // Shows nothing unless `enabled` (stderr is a terminal).
  Progress(std::ostream& out, bool enabled, std::size_t frames);
  void start_frame(double frame, std::size_t points);
  void advance(std::size_t points);
  // Clears the bar, so that what follows starts on a clean line.
  void finish();

 private:
  void draw(bool always);
  std::ostream& out_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_, drawn_;
  ProgressState state_;
  std::size_t frame_points_ = 0, frame_done_ = 0;
  bool started_ = false;
};

// Points per second with an SI suffix: "1.92M".
std::string format_rate(double per_second);

}  // namespace probedeform
