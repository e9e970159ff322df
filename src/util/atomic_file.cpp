#include "util/atomic_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstring>
#include <random>

#include "util/error.hpp"
#include "util/fd_streambuf.hpp"
#include "util/signal_cleanup.hpp"

namespace probedeform {

namespace {

constexpr std::string_view kMarker = ".probedeform-";
constexpr std::size_t kRandomLength = 6;
constexpr std::size_t kHashLength = 8;

// FNV-1a, 32 bits: keeps two destinations whose shortened names agree apart.
std::uint32_t name_hash(std::string_view name) {
  std::uint32_t hash = 2166136261u;
  for (unsigned char c : name) hash = (hash ^ c) * 16777619u;
  return hash;
}

// At most `limit` bytes of `name`, not cutting a UTF-8 character in two.
std::string_view shortened(std::string_view name, std::size_t limit) {
  if (name.size() <= limit) return name;
  std::size_t end = limit;
  while (end > 0 && (static_cast<unsigned char>(name[end]) & 0xC0) == 0x80) --end;
  return name.substr(0, end);
}

std::string random_suffix() {
  static constexpr char kAlphabet[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  thread_local std::mt19937_64 generator{std::random_device{}()};
  std::string suffix(kRandomLength, 'x');
  for (char& c : suffix) c = kAlphabet[generator() % (sizeof kAlphabet - 1)];
  return suffix;
}

std::filesystem::path folder_of(const std::filesystem::path& path) {
  return path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
}

bool is_path_error(int error) {
  return error == ENOENT || error == ENOTDIR || error == EISDIR || error == ENAMETOOLONG;
}

// Removes the temporary files of `prefix` in `folder` that no live writer holds locked:
// each was left by a run that was killed before it could clean up.
void remove_stale(int folder, const std::string& prefix) {
  const int listing_fd = ::openat(folder, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (listing_fd < 0) return;
  DIR* listing = ::fdopendir(listing_fd);
  if (listing == nullptr) {
    ::close(listing_fd);
    return;
  }
  while (const dirent* entry = ::readdir(listing)) {
    const std::string_view name = entry->d_name;
    if (name.size() != prefix.size() + kRandomLength || !name.starts_with(prefix)) continue;
    const int fd = ::openat(folder, entry->d_name, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat status {};
    if (::fstat(fd, &status) == 0 && S_ISREG(status.st_mode) && ::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      ::unlinkat(folder, entry->d_name, 0);
    }
    ::close(fd);
  }
  ::closedir(listing);
}

// Whether `name` in `folder` is still the file open as `fd`.
bool still_named(int folder, const std::string& name, int fd) {
  struct stat named {
  }, open{};
  return ::fstatat(folder, name.c_str(), &named, AT_SYMLINK_NOFOLLOW) == 0 && ::fstat(fd, &open) == 0 &&
         named.st_dev == open.st_dev && named.st_ino == open.st_ino;
}

}  // namespace

[[noreturn]] void throw_system_error(const std::string& subject, const std::string& what, int error) {
  const std::string message = subject + ": " + what + ": " + std::strerror(error);
  if (is_path_error(error)) throw InputError(message);
  throw EnvironmentError(message);
}

std::string AtomicFile::temporary_prefix(const std::filesystem::path& destination) {
  const std::string name = destination.filename().string();
  char hash[kHashLength + 1];
  std::snprintf(hash, sizeof hash, "%08x", name_hash(name));
  const std::size_t fixed = 2 + kHashLength + kMarker.size() + kRandomLength;  // the two dots, hash, marker, suffix
  std::string prefix(1, '.');
  prefix.append(shortened(name, NAME_MAX - fixed)).append(1, '.').append(hash).append(kMarker);
  return prefix;
}

struct AtomicFile::State {
  std::filesystem::path destination;
  int folder = -1;
  int fd = -1;
  std::string temporary;  // the name inside folder
  std::unique_ptr<RemovedOnSignal> on_signal;
  std::unique_ptr<FdStreambuf> buffer;
  std::unique_ptr<std::ostream> stream;
  bool committed = false;

  [[noreturn]] void fail(const std::string& what, int error) const {
    throw_system_error(destination.string(), what, error);
  }
  // The stream's own error if it has one, else `fallback`.
  int stream_error(int fallback) const { return buffer->error() != 0 ? buffer->error() : fallback; }
};

AtomicFile::AtomicFile(const std::filesystem::path& destination) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.destination = destination;
  const std::string name = destination.filename().string();
  if (name.empty() || name == "." || name == "..") throw InputError(destination.string() + ": not a file name");
  const std::filesystem::path folder = folder_of(destination);
  s.folder = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (s.folder < 0) s.fail("cannot write into its folder", errno);
  const std::string prefix = temporary_prefix(destination);
  remove_stale(s.folder, prefix);
  for (int attempt = 0;; ++attempt) {
    s.temporary = prefix + random_suffix();
    // Created and registered as one step: a signal, in any thread, at any moment after the
    // file appears removes it (and the destructor does, after any failure).
    s.on_signal.reset();
    s.on_signal = std::make_unique<RemovedOnSignal>((folder / s.temporary).string(), [&s] {
      return ::openat(s.folder, s.temporary.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    });
    s.fd = s.on_signal->descriptor();
    if (s.fd >= 0) {
      ::flock(s.fd, LOCK_EX);
      // Another run's stale sweep may have taken the lock first, in the moment before ours,
      // and removed the name: then the file is no longer the one at that name.
      if (still_named(s.folder, s.temporary, s.fd)) break;
      ::close(s.fd);
      s.fd = -1;
      if (attempt == 100) {
        ::close(s.folder);
        s.fail("cannot create a temporary file beside it", EAGAIN);
      }
      continue;
    }
    const int error = errno;
    s.on_signal.reset();  // the name is someone else's
    if (error != EEXIST || attempt == 100) {
      ::close(s.folder);
      s.fail("cannot create a temporary file beside it", error);
    }
  }
  s.buffer = std::make_unique<FdStreambuf>(s.fd);
  s.stream = std::make_unique<std::ostream>(s.buffer.get());
}

AtomicFile::~AtomicFile() {
  State& s = *state_;
  s.stream.reset();
  if (s.fd >= 0) ::close(s.fd);
  if (!s.committed) ::unlinkat(s.folder, s.temporary.c_str(), 0);
  ::close(s.folder);
}

std::ostream& AtomicFile::stream() { return *state_->stream; }

int AtomicFile::descriptor() const { return state_->fd; }

void AtomicFile::flush() {
  State& s = *state_;
  s.stream->flush();
  if (!*s.stream) s.fail("cannot write", s.stream_error(EIO));
}

void AtomicFile::commit() {
  State& s = *state_;
  flush();
  if (::fsync(s.fd) != 0) s.fail("cannot write", errno);
  const int fd = s.fd;
  s.fd = -1;
  if (::close(fd) != 0) s.fail("cannot write", errno);
  const std::string name = s.destination.filename().string();
  if (::renameat(s.folder, s.temporary.c_str(), s.folder, name.c_str()) != 0) s.fail("cannot write", errno);
  s.committed = true;
  // The rename is in the folder's data: flushed, it survives a crash of the machine.
  if (::fsync(s.folder) != 0 && errno != EINVAL) s.fail("cannot write", errno);
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(path);
  write(file.stream());
  file.commit();
}

}  // namespace probedeform
