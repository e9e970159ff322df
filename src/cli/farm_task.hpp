#pragma once
// What one farm task of `deform` does (docs/farm.md): its chunk of the frame list
// (--chunk I/N, --chunk-size K), less the frames already complete (--skip-existing), and the
// manifest of what it writes (--manifest), a record saved as each frame reaches the disk.
// A frame split into parts (cli/frame_parts.hpp) is one job per part: chunks cut the list of
// parts, and each part is skipped, recorded and checked on its own.
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "cli/deform_command.hpp"
#include "cli/deform_plan.hpp"
#include "cli/task_manifest.hpp"
#include "util/error.hpp"

namespace probedeform {

class FarmTask {
 public:
  // `all`: every frame of --frames. Says once on `log` which frames it leaves alone. Saves the
  // manifest at once, so that a task with nothing to do leaves one too.
  FarmTask(const DeformOptions& options, const std::vector<FrameJob>& all, std::ostream& log);

  // The frames to deform, in order.
  const std::vector<FrameJob>& jobs() const { return jobs_; }
  bool has_manifest() const { return manifest_.has_value(); }

  // Reads the header of every frame to deform (deform_plan.hpp), so that a bad frame stops
  // the task before anything is written; the bad frame is recorded as the task's failure.
  void check_headers();

  // The frame's deformation starts now (until it is written, a signal records it as cancelled).
  void frame_started(const FrameJob& job);
  // The frame is on disk: recorded, with its input's point count and attribute names.
  void frame_written(const FrameJob& job, std::uint64_t points, std::vector<std::string> attributes, double seconds,
                     const std::string& backend);
  // The task stops at `job` with `error`: recorded with the exit status it will give.
  void frame_failed(const FrameJob& job, const Error& error);

 private:
  std::vector<FrameJob> jobs_;
  std::optional<TaskManifest> manifest_;
  std::map<std::pair<double, std::string>, std::string> started_;  // (frame, part): when it started
};

}  // namespace probedeform
