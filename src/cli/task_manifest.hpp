#pragma once
// The manifest of one `deform --manifest FILE.json` task (cli/manifest.hpp): the records a
// previous run of the task left (kept for the frames it does not deform again), and each
// frame recorded as soon as it is on disk, the file rewritten atomically every time, so that
// a task killed mid-run leaves a manifest of exactly the frames it finished. A task stopped
// by SIGTERM, SIGINT or SIGHUP also records the frames it was working on as cancelled, with
// the exit status 128 + the signal (cli/manifest_on_signal.hpp).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/manifest.hpp"
#include "cli/manifest_on_signal.hpp"

namespace probedeform {

class TaskManifest {
 public:
  // Reads `path` where it exists and records `sequence` (a manifest of another sequence is
  // another job's, and is replaced); InputError where it exists and is not a manifest.
  TaskManifest(std::filesystem::path path, std::optional<ManifestSequence> sequence);

  // The record of `frame`'s `part` whose output is on disk unchanged (same size and
  // checksum), or null.
  const FrameRecord* complete_record(double frame, const std::string& output, const std::string& part = "") const;

  // The frame's part is being worked on from now until it is recorded: a signal records it
  // as cancelled.
  void started(double frame, const std::string& part, const std::string& input);
  // Records a frame just written (hashing its input and output) and saves the manifest.
  void record(FrameRecord record);
  // Records the frame a task stopped at, and saves the manifest.
  void record_failure(double frame, const std::string& part, const std::string& input, int status,
                      const std::string& message);
  // Saves the manifest as it is (a task with nothing to do still leaves one).
  void save() const;

  const Manifest& manifest() const { return manifest_; }

 private:
  // The manifest as each recorded signal would leave it, for the handler.
  void prepare_for_signals();

  std::filesystem::path path_;
  Manifest manifest_;
  std::vector<FrameFailure> in_progress_;  // as a signal records them, less status and message
  std::unique_ptr<ManifestOnSignal> on_signal_;
};

// A record of the frame with what `deform` knew of it; record() adds the files' sizes and
// checksums, `machine` and `finished`.
FrameRecord frame_record(double frame, const std::string& input, const std::string& output, std::uint64_t points,
                         std::vector<std::string> attributes, double seconds, std::string backend, std::string started);

}  // namespace probedeform
