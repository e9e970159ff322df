#pragma once
// Temporary files removed when the process is told to stop. The command line's contract:
// SIGINT, SIGTERM and SIGHUP remove every temporary file and exit 130, 143 and 129
// (128 + the signal), so an interrupted write leaves nothing behind. A library user who
// installs no handler keeps the signals' own behaviour; the registry costs nothing then.
#include <functional>
#include <string>

namespace probedeform {

// Installs the handlers for SIGINT, SIGTERM and SIGHUP. Call once, early in main().
void install_signal_cleanup();

// Creates a file and, while this lives, has a signal handled by install_signal_cleanup's
// handlers remove it before the process exits. Holds a copy of the path in a fixed slot:
// the handler may only unlink, never allocate.
//
// Registering and creating are one step no handler can come between: a signal that
// arrives meanwhile is handled once the file exists (and removes it), and once a handler
// has begun, no thread creates another file (it waits, with the stop signals blocked,
// for the process to end), so a temporary can never appear after the handler's sweep.
class RemovedOnSignal {
 public:
  // `create` makes the file at `path` and returns its descriptor, or -1 with errno set; then
  // nothing is registered and descriptor() is -1, errno kept. Throws std::length_error when
  // every slot is taken (hundreds of writes at once).
  RemovedOnSignal(const std::string& path, const std::function<int()>& create);
  ~RemovedOnSignal();
  RemovedOnSignal(const RemovedOnSignal&) = delete;
  RemovedOnSignal& operator=(const RemovedOnSignal&) = delete;

  int descriptor() const { return fd_; }

 private:
  int slot_ = -1;
  int fd_ = -1;
};

}  // namespace probedeform
