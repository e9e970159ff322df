#include "util/signal_cleanup.hpp"

#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstring>
#include <stdexcept>

namespace probedeform {

namespace {

// A slot is free, held by a thread creating its file (the handler waits for it), or holds
// the path of a file the handler removes.
enum SlotState : int { kFree = 0, kCreating = 1, kHeld = 2 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX] = {};
};

// Writes in flight at once: one per frame being saved, a handful in practice.
constexpr int kSlots = 256;
std::array<Slot, kSlots> slots;
// Set by the first handler: from then on no thread creates a file.
std::atomic<bool> stopping{false};

void remove_and_exit(int signal) {
  stopping.store(true);
  for (Slot& slot : slots) {
    int state = slot.state.load();
    // The creating thread blocks the stop signals, so it is never this one, and it is
    // inside one system call: the wait is short.
    while (state == kCreating) state = slot.state.load();
    if (state == kHeld) ::unlink(slot.path);
  }
  ::_exit(128 + signal);
}

// The stop signals blocked in the calling thread while it lives.
class StopSignalsBlocked {
 public:
  StopSignalsBlocked() {
    sigset_t stop;
    sigemptyset(&stop);
    for (int signal : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&stop, signal);
    ::pthread_sigmask(SIG_BLOCK, &stop, &previous_);
  }
  ~StopSignalsBlocked() { ::pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  StopSignalsBlocked(const StopSignalsBlocked&) = delete;
  StopSignalsBlocked& operator=(const StopSignalsBlocked&) = delete;

 private:
  sigset_t previous_;
};

}  // namespace

void install_signal_cleanup() {
  struct sigaction action {};
  action.sa_handler = remove_and_exit;
  sigfillset(&action.sa_mask);  // a second signal waits until the first has cleaned up
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(signal, &action, nullptr);
}

RemovedOnSignal::RemovedOnSignal(const std::string& path, const std::function<int()>& create) {
  if (path.size() >= PATH_MAX) throw std::length_error("temporary path longer than PATH_MAX");
  const StopSignalsBlocked blocked;
  for (int i = 0; i < kSlots && slot_ < 0; ++i) {
    int expected = kFree;
    if (slots[i].state.compare_exchange_strong(expected, kCreating)) slot_ = i;
  }
  if (slot_ < 0) throw std::length_error("more temporary files at once than the signal handler can track");
  Slot& slot = slots[slot_];
  if (stopping.load()) {
    // A handler is removing every temporary and ending the process: create nothing more.
    slot.state.store(kFree);
    for (;;) ::pause();
  }
  std::memcpy(slot.path, path.c_str(), path.size() + 1);
  fd_ = create();
  if (fd_ < 0) {
    const int error = errno;
    slot.state.store(kFree);
    slot_ = -1;
    errno = error;
    return;
  }
  slot.state.store(kHeld);
}

RemovedOnSignal::~RemovedOnSignal() {
  if (slot_ >= 0) slots[slot_].state.store(kFree);
}

}  // namespace probedeform
