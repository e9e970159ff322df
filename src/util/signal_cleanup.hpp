#pragma once
// Temporary files removed when the process is told to stop. The command line's contract:
// SIGINT, SIGTERM and SIGHUP remove every temporary file and exit 130, 143 and 129
// (128 + the signal), so an interrupted write leaves nothing behind. A library user who
// installs no handler keeps the signals' own behaviour; the registry costs nothing then.
#include <string>

namespace probedeform {

// Installs the handlers for SIGINT, SIGTERM and SIGHUP. Call once, early in main().
void install_signal_cleanup();

// While one of these lives, a signal handled by install_signal_cleanup's handlers removes
// `path` before the process exits. Holds a copy of the path in a fixed slot: the handler
// may only unlink, never allocate.
class RemovedOnSignal {
 public:
  // Throws std::length_error when every slot is taken (hundreds of writes at once).
  explicit RemovedOnSignal(const std::string& path);
  ~RemovedOnSignal();
  RemovedOnSignal(const RemovedOnSignal&) = delete;
  RemovedOnSignal& operator=(const RemovedOnSignal&) = delete;

 private:
  int slot_;
};

}  // namespace probedeform
