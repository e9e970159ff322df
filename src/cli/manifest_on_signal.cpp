#include "cli/manifest_on_signal.hpp"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "util/atomic_file.hpp"

namespace probedeform {

namespace {

constexpr int kSignals[kRecordedSignals] = {SIGTERM, SIGINT, SIGHUP};

struct Prepared {
  std::array<std::string, kRecordedSignals> texts;
};

// Whoever takes the pointer out owns the texts: the handler (exchange with null, then the
// process ends) or prepare() and the destructor (which delete only what they took), so
// that texts being written are never freed.
std::atomic<Prepared*> prepared{nullptr};
char manifest_path[PATH_MAX];
char temporary_path[PATH_MAX];
struct sigaction previous[kRecordedSignals];
bool installed[kRecordedSignals];

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

void record_and_go_on(int signal) {
  int index = 0;
  while (index + 1 < kRecordedSignals && kSignals[index] != signal) ++index;
  if (Prepared* texts = prepared.exchange(nullptr, std::memory_order_acq_rel)) {
    const std::string& text = texts->texts[index];
    const int fd = ::open(temporary_path, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd >= 0) {
      const bool written = write_all(fd, text.data(), text.size()) && ::fsync(fd) == 0;
      ::close(fd);
      if (!written || ::rename(temporary_path, manifest_path) != 0) ::unlink(temporary_path);
    }
  }
  const struct sigaction& before = previous[index];
  if (before.sa_handler == SIG_DFL) {
    // The signal's own end (blocked while this runs, it is delivered once this returns).
    ::sigaction(signal, &before, nullptr);
    ::raise(signal);
  } else if ((before.sa_flags & SA_SIGINFO) == 0 && before.sa_handler != SIG_IGN) {
    before.sa_handler(signal);
  }
}

}  // namespace

int recorded_signal_number(int index) { return kSignals[index]; }

ManifestOnSignal::ManifestOnSignal(const std::filesystem::path& manifest) {
  const std::filesystem::path folder = manifest.has_parent_path() ? manifest.parent_path() : ".";
  // A name the next atomic write of the manifest removes if this one is ever left behind
  // (the same stem as its own temporary files, and as long).
  const std::string temporary = (folder / (AtomicFile::temporary_prefix(manifest) + "signal")).string();
  if (manifest.string().size() >= PATH_MAX || temporary.size() >= PATH_MAX) {
    throw std::length_error("manifest path longer than PATH_MAX");
  }
  std::memcpy(manifest_path, manifest.c_str(), manifest.string().size() + 1);
  std::memcpy(temporary_path, temporary.c_str(), temporary.size() + 1);
  struct sigaction action {};
  action.sa_handler = record_and_go_on;
  sigfillset(&action.sa_mask);  // a second signal waits until the first has been recorded
  for (int i = 0; i < kRecordedSignals; ++i) {
    installed[i] = false;
    if (::sigaction(kSignals[i], nullptr, &previous[i]) != 0) continue;
    if ((previous[i].sa_flags & SA_SIGINFO) == 0 && previous[i].sa_handler == SIG_IGN) continue;
    installed[i] = ::sigaction(kSignals[i], &action, nullptr) == 0;
  }
}

ManifestOnSignal::~ManifestOnSignal() {
  for (int i = 0; i < kRecordedSignals; ++i) {
    if (installed[i]) ::sigaction(kSignals[i], &previous[i], nullptr);
  }
  delete prepared.exchange(nullptr, std::memory_order_acq_rel);
}

void ManifestOnSignal::prepare(std::array<std::string, kRecordedSignals> texts) {
  auto* fresh = new Prepared;
  fresh->texts = std::move(texts);
  delete prepared.exchange(fresh, std::memory_order_acq_rel);
}

}  // namespace probedeform
