#include "cli/task_manifest.hpp"

#include <system_error>

#include "util/error.hpp"

namespace probedeform {

TaskManifest::TaskManifest(std::filesystem::path path, std::optional<ManifestSequence> sequence)
    : path_(std::move(path)) {
  std::error_code error;
  if (std::filesystem::exists(path_, error)) {
    Manifest previous = load_manifest(path_);
    if (previous.sequence == sequence) manifest_ = std::move(previous);
  }
  manifest_.sequence = std::move(sequence);
}

const FrameRecord* TaskManifest::complete_record(double frame, const std::string& output) const {
  const FrameRecord* record = find_frame(manifest_, frame);
  if (!record || record->output.path != output) return nullptr;
  std::error_code error;
  const auto bytes = std::filesystem::file_size(output, error);
  if (error || bytes != record->output.bytes) return nullptr;
  try {
    return file_checksum(output) == record->output.checksum ? record : nullptr;
  } catch (const Error&) {
    return nullptr;
  }
}

void TaskManifest::record(FrameRecord record) {
  record.input = record_file(record.input.path);
  record.output = record_file(record.output.path);
  record.machine = machine_name();
  record.finished = utc_timestamp();
  add_frame(manifest_, std::move(record));
  save();
}

void TaskManifest::record_failure(double frame, const std::string& input, int status, const std::string& message) {
  add_failure(manifest_, FrameFailure{frame, input, status, message, machine_name(), utc_timestamp()});
  save();
}

void TaskManifest::save() const { save_manifest(path_, manifest_); }

FrameRecord frame_record(double frame, const std::string& input, const std::string& output, std::uint64_t points,
                         std::vector<std::string> attributes, double seconds, std::string backend,
                         std::string started) {
  FrameRecord record;
  record.frame = frame;
  record.input.path = input;
  record.output.path = output;
  record.points = points;
  record.attributes = std::move(attributes);
  record.seconds = seconds;
  record.backend = std::move(backend);
  record.started = std::move(started);
  return record;
}

}  // namespace probedeform
