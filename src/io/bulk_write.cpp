#include "io/bulk_write.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>

namespace probedeform::io {

namespace {

// Below this, the page cache's copy costs less than a direct write's wait on the disk.
constexpr std::size_t kDirectMinimum = std::size_t{8} << 20;

// Writes all of `bytes` at the descriptor's offset; the errno of a refusal, or 0. With
// `direct`, a write the file system refuses as such (EINVAL) gives EINVAL back at once,
// with nothing of that write done, for the caller to go on without O_DIRECT.
int write_all(int fd, const std::byte* data, std::size_t count, bool direct, std::size_t& written) {
  written = 0;
  while (written < count) {
    // Direct writes in pieces of at most 1 GiB, a multiple of the block.
    const std::size_t piece = direct ? std::min(count - written, std::size_t{1} << 30) : count - written;
    const ::ssize_t done = ::write(fd, data + written, piece);
    if (done < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (done == 0) return ENOSPC;  // a full device, on some file systems
    written += static_cast<std::size_t>(done);
    // A short direct write leaves an offset off the block: the rest goes the ordinary way.
    if (direct && written % kDirectBlock != 0 && written < count) return EINVAL;
  }
  return 0;
}

void plain(int fd, const std::byte* data, std::size_t count, const std::string& destination) {
  std::size_t written = 0;
  if (const int error = write_all(fd, data, count, false, written)) {
    throw_system_error(destination, "cannot write", error);
  }
}

}  // namespace

void write_bulk(AtomicFile& file, std::span<const std::byte> bytes, const std::string& destination) {
  file.flush();
  const int fd = file.descriptor();
  const ::off_t at = ::lseek(fd, 0, SEEK_CUR);
  if (at < 0) throw_system_error(destination, "cannot write", errno);
  const auto offset = static_cast<std::size_t>(at);
  const auto address = reinterpret_cast<std::uintptr_t>(bytes.data());
  const bool congruent = (address - offset) % kDirectBlock == 0;
  if (bytes.size() < kDirectMinimum || !congruent) return plain(fd, bytes.data(), bytes.size(), destination);

  // [0, head) to the block boundary, [head, head + body) direct, the rest after.
  const std::size_t head = (kDirectBlock - offset % kDirectBlock) % kDirectBlock;
  const std::size_t body = (bytes.size() - head) / kDirectBlock * kDirectBlock;
  plain(fd, bytes.data(), head, destination);
  const int flags = ::fcntl(fd, F_GETFL);
  std::size_t done = 0;
  if (flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_DIRECT) == 0) {
    const int error = write_all(fd, bytes.data() + head, body, true, done);
    if (::fcntl(fd, F_SETFL, flags) != 0) throw_system_error(destination, "cannot write", errno);
    if (error != 0 && error != EINVAL) throw_system_error(destination, "cannot write", error);
  }
  plain(fd, bytes.data() + head + done, bytes.size() - head - done, destination);
}

}  // namespace probedeform::io
