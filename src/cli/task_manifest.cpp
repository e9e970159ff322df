#include "cli/task_manifest.hpp"

#include <string>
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
  on_signal_ = std::make_unique<ManifestOnSignal>(path_);
  prepare_for_signals();
}

const FrameRecord* TaskManifest::complete_record(double frame, const std::string& output,
                                                 const std::string& part) const {
  const FrameRecord* record = find_frame(manifest_, frame, part);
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

namespace {

// What a signal stopping the task says of the frame it was working on. The three are of one
// length, so that prepare_for_signals serialises the manifest once, with stand-ins as long,
// and writes each signal's into a copy.
constexpr const char* kCancelled[kRecordedSignals] = {
    "cancelled by SIGTERM (scancel, a time limit, pre-emption, kill)",
    "cancelled by SIGINT (an interrupt, as Ctrl-C or kill -INT send)",
    "cancelled by SIGHUP (a hang-up: its terminal or session closed)"};
constexpr std::size_t kCancelledLength = std::char_traits<char>::length(kCancelled[0]);
static_assert(std::char_traits<char>::length(kCancelled[1]) == kCancelledLength &&
              std::char_traits<char>::length(kCancelled[2]) == kCancelledLength);
constexpr const char* kCancelledTail =
    " while being deformed; its output is not recorded, and --skip-existing redoes it";
// The status's stand-in: three digits, as 128 + each recorded signal (143, 130, 129).
constexpr int kStatusMark = 999;

// Writes `with` over every occurrence of `mark` in `text` (of the same length).
void overwrite_all(std::string& text, const std::string& mark, const std::string& with) {
  for (std::size_t at = text.find(mark); at != std::string::npos; at = text.find(mark, at + mark.size())) {
    text.replace(at, with.size(), with);
  }
}

}  // namespace

void TaskManifest::started(double frame, const std::string& part, const std::string& input) {
  std::erase_if(in_progress_, [&](const FrameFailure& f) { return f.frame == frame && f.part == part; });
  in_progress_.push_back(FrameFailure{frame, input, 0, {}, machine_name(), utc_timestamp(), part});
  prepare_for_signals();
}

void TaskManifest::record(FrameRecord record) {
  record.input = record_file(record.input.path);
  record.output = record_file(record.output.path);
  record.machine = machine_name();
  record.finished = utc_timestamp();
  std::erase_if(in_progress_, [&](const FrameFailure& f) { return f.frame == record.frame && f.part == record.part; });
  add_frame(manifest_, std::move(record));
  // Prepared first: a signal between the two finds the frame recorded either way.
  prepare_for_signals();
  save();
}

void TaskManifest::record_failure(double frame, const std::string& part, const std::string& input, int status,
                                  const std::string& message) {
  std::erase_if(in_progress_, [&](const FrameFailure& f) { return f.frame == frame && f.part == part; });
  add_failure(manifest_, FrameFailure{frame, input, status, message, machine_name(), utc_timestamp(), part});
  prepare_for_signals();
  save();
}

void TaskManifest::prepare_for_signals() {
  const std::string message_mark(kCancelledLength, '@');
  std::string text;
  if (in_progress_.empty()) {
    text = manifest_text(manifest_);
  } else {
    Manifest stopped = manifest_;
    for (FrameFailure failure : in_progress_) {
      failure.status = kStatusMark;
      failure.message = message_mark + kCancelledTail;
      add_failure(stopped, std::move(failure));
    }
    text = manifest_text(stopped);
  }
  std::array<std::string, kRecordedSignals> texts;
  for (int i = 0; i < kRecordedSignals; ++i) {
    std::string& signal_text = texts[static_cast<std::size_t>(i)] = text;
    if (in_progress_.empty()) continue;
    // The stand-ins as the manifest's own dump writes them: `"status": 999`.
    overwrite_all(signal_text, "\"status\": " + std::to_string(kStatusMark),
                  "\"status\": " + std::to_string(128 + recorded_signal_number(i)));
    overwrite_all(signal_text, message_mark, kCancelled[i]);
  }
  on_signal_->prepare(std::move(texts));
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
