#pragma once
// A task's manifest as it must read if the task is stopped now. SIGTERM (what `scancel`, a
// time limit and pre-emption send), SIGINT and SIGHUP would otherwise end a task between two
// saves of its manifest, leaving the frames it was working on unrecorded. While a
// ManifestOnSignal lives, each of those signals first writes the text prepared for it (the
// manifest with those frames recorded as cancelled) over the manifest, then goes on to the
// handler that was there before (util/signal_cleanup.hpp's, which removes the temporary
// files and exits 128 + the signal), so the exit status stays the contract's.
//
// The handler may only use calls that are safe in a signal handler: the texts are made
// beforehand, and it writes one to a temporary file beside the manifest and renames it over
// the manifest (a reader sees the old manifest or the new). One ManifestOnSignal at a time.
#include <array>
#include <filesystem>
#include <string>

namespace probedeform {

// The signals a task records, in the order of prepare()'s texts.
inline constexpr int kRecordedSignals = 3;
// SIGTERM, SIGINT and SIGHUP's numbers.
int recorded_signal_number(int index);

class ManifestOnSignal {
 public:
  // Installs the handlers for `manifest` (none where a signal is ignored: nohup).
  explicit ManifestOnSignal(const std::filesystem::path& manifest);
  // Restores the handlers that were there.
  ~ManifestOnSignal();
  ManifestOnSignal(const ManifestOnSignal&) = delete;
  ManifestOnSignal& operator=(const ManifestOnSignal&) = delete;

  // What the manifest must read after each signal (index as recorded_signal_number), from now on.
  void prepare(std::array<std::string, kRecordedSignals> texts);
};

}  // namespace probedeform
