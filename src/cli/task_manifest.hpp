#pragma once
// The manifest of one `deform --manifest FILE.json` task (cli/manifest.hpp): the records a
// previous run of the task left (kept for the frames it does not deform again), and each
// frame recorded as soon as it is on disk, the file rewritten atomically every time, so that
// a task killed mid-run leaves a manifest of exactly the frames it finished.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli/manifest.hpp"

namespace probedeform {

class TaskManifest {
 public:
  // Reads `path` where it exists and records `sequence` (a manifest of another sequence is
  // another job's, and is replaced); InputError where it exists and is not a manifest.
  TaskManifest(std::filesystem::path path, std::optional<ManifestSequence> sequence);

  // The record of `frame` whose output is on disk unchanged (same size and checksum), or null.
  const FrameRecord* complete_record(double frame, const std::string& output) const;

  // Records a frame just written (hashing its input and output) and saves the manifest.
  void record(FrameRecord record);
  // Records the frame a task stopped at, and saves the manifest.
  void record_failure(double frame, const std::string& input, int status, const std::string& message);
  // Saves the manifest as it is (a task with nothing to do still leaves one).
  void save() const;

  const Manifest& manifest() const { return manifest_; }

 private:
  std::filesystem::path path_;
  Manifest manifest_;
};

// A record of the frame with what `deform` knew of it; record() adds the files' sizes and
// checksums, `machine` and `finished`.
FrameRecord frame_record(double frame, const std::string& input, const std::string& output, std::uint64_t points,
                         std::vector<std::string> attributes, double seconds, std::string backend, std::string started);

}  // namespace probedeform
