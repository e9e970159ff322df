#include "util/fd_streambuf.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace probedeform {

FdStreambuf::FdStreambuf(int fd) : fd_(fd) { setp(buffer_.data(), buffer_.data() + buffer_.size()); }

bool FdStreambuf::write_all(const char* data, std::size_t count) {
  if (error_ != 0) return false;
  while (count > 0) {
    const ssize_t written = ::write(fd_, data, count);
    if (written < 0) {
      if (errno == EINTR) continue;
      error_ = errno;
      return false;
    }
    // A write that takes nothing without an error is a full device on some file systems.
    if (written == 0) {
      error_ = ENOSPC;
      return false;
    }
    data += written;
    count -= static_cast<std::size_t>(written);
  }
  return true;
}

bool FdStreambuf::drain() {
  const bool ok = write_all(pbase(), static_cast<std::size_t>(pptr() - pbase()));
  setp(buffer_.data(), buffer_.data() + buffer_.size());
  return ok;
}

FdStreambuf::int_type FdStreambuf::overflow(int_type c) {
  if (!drain()) return traits_type::eof();
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  *pptr() = traits_type::to_char_type(c);
  pbump(1);
  return c;
}

std::streamsize FdStreambuf::xsputn(const char* data, std::streamsize count) {
  const auto room = epptr() - pptr();
  if (count <= room) {
    std::memcpy(pptr(), data, static_cast<std::size_t>(count));
    pbump(static_cast<int>(count));
    return count;
  }
  // Larger than the room left: the buffered bytes, then these, straight to the file.
  if (!drain() || !write_all(data, static_cast<std::size_t>(count))) return 0;
  return count;
}

int FdStreambuf::sync() { return drain() ? 0 : -1; }

FdStreambuf::pos_type FdStreambuf::seekoff(off_type offset, std::ios_base::seekdir direction,
                                           std::ios_base::openmode which) {
  if (!(which & std::ios_base::out) || !drain()) return pos_type(off_type(-1));
  const int whence = direction == std::ios_base::beg ? SEEK_SET : direction == std::ios_base::cur ? SEEK_CUR : SEEK_END;
  const off_t at = ::lseek(fd_, static_cast<off_t>(offset), whence);
  if (at < 0) {
    error_ = errno;
    return pos_type(off_type(-1));
  }
  return pos_type(static_cast<off_type>(at));
}

FdStreambuf::pos_type FdStreambuf::seekpos(pos_type position, std::ios_base::openmode which) {
  return seekoff(off_type(position), std::ios_base::beg, which);
}

}  // namespace probedeform
