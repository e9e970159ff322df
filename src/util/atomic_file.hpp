#pragma once
// Writes a file so that readers never see a partial one, and a failure loses nothing: the
// bytes go to a temporary file beside the destination, checked to the last byte and
// flushed to the disk (fsync), which is renamed over the destination only once complete;
// the folder is then flushed too, so the rename survives a crash. On any failure the
// temporary file is removed and the destination (an input written in place included) is
// untouched.
//
// The temporary file is created exclusively (O_EXCL, O_NOFOLLOW: a planted file or
// symbolic link is never followed or reused), named ".<destination>.<hash>.probedeform-XXXXXX"
// (the destination's name shortened so that the whole fits NAME_MAX, the hash of the whole
// name keeping shortened names apart), and held under an exclusive flock() while it is
// written. A temporary file of the same destination that nobody holds was left by a killed
// run; the next write of that destination removes it. Signals: util/signal_cleanup.hpp.
//
// Errors: EnvironmentError (exit 3) where the system refused (full disk, quota, I/O error,
// a read-only or unwritable folder), InputError (exit 2) where the path itself cannot be a
// file (a missing folder, a folder in the way); each one line naming the destination.
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

namespace probedeform {

class AtomicFile {
 public:
  // Creates the temporary file (after removing stale ones of `destination`).
  explicit AtomicFile(const std::filesystem::path& destination);
  // Removes the temporary file unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // The temporary file, as a seekable binary stream.
  std::ostream& stream();
  // Writes out what the stream buffers; throws EnvironmentError if the system refused any
  // of it. For writers that then read or patch the file through descriptor().
  void flush();
  // The temporary file's descriptor, open for reading and writing.
  int descriptor() const;
  // Flushes, checks, fsyncs, closes and renames over the destination, then fsyncs the folder.
  void commit();

  // The name's stem that every temporary file of `destination` begins with (for tests).
  static std::string temporary_prefix(const std::filesystem::path& destination);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Calls `write` with the stream of an AtomicFile onto `path`, then commits it. If `write`
// throws, the temporary file is removed and the exception propagates.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

// Throws the error that the system's `error` (an errno) means for `subject` when `what`
// failed: EnvironmentError, or InputError for a path that cannot be a file.
[[noreturn]] void throw_system_error(const std::string& subject, const std::string& what, int error);

}  // namespace probedeform
