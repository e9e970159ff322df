#include "util/signal_cleanup.hpp"

#include <limits.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstring>
#include <stdexcept>

namespace probedeform {

namespace {

// A slot is free, being filled, or holds a path the handler removes.
enum SlotState : int { kFree = 0, kFilling = 1, kHeld = 2 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX] = {};
};

// Writes in flight at once: one per frame being saved, a handful in practice.
constexpr int kSlots = 256;
std::array<Slot, kSlots> slots;

void remove_and_exit(int signal) {
  for (Slot& slot : slots) {
    if (slot.state.load(std::memory_order_acquire) == kHeld) ::unlink(slot.path);
  }
  ::_exit(128 + signal);
}

}  // namespace

void install_signal_cleanup() {
  struct sigaction action {};
  action.sa_handler = remove_and_exit;
  sigfillset(&action.sa_mask);  // a second signal waits until the first has cleaned up
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(signal, &action, nullptr);
}

RemovedOnSignal::RemovedOnSignal(const std::string& path) : slot_(-1) {
  if (path.size() >= PATH_MAX) throw std::length_error("temporary path longer than PATH_MAX");
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!slots[i].state.compare_exchange_strong(expected, kFilling, std::memory_order_acq_rel)) continue;
    std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
    slots[i].state.store(kHeld, std::memory_order_release);
    slot_ = i;
    return;
  }
  throw std::length_error("more temporary files at once than the signal handler can track");
}

RemovedOnSignal::~RemovedOnSignal() { slots[slot_].state.store(kFree, std::memory_order_release); }

}  // namespace probedeform
