#include "io/mapped_file.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <system_error>

#include "util/error.hpp"

namespace probedeform::io::detail {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, std::string_view action, int error) {
  throw IoError(path.string() + ": " + std::string(action) + ": " + std::generic_category().message(error));
}

// Closes the descriptor on every path out of the constructor.
struct Descriptor {
  int fd;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

MappedFile::MappedFile(const std::filesystem::path& path) {
  const Descriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (file.fd < 0) fail(path, "cannot open", errno);
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) fail(path, "cannot open", errno);
  if (S_ISDIR(info.st_mode)) fail(path, "cannot open", EISDIR);

  if (S_ISREG(info.st_mode)) {
    size_ = static_cast<std::size_t>(info.st_size);
    if (size_ == 0) return;  // mmap refuses empty ranges
    // MAP_POPULATE maps every page now, in one call, rather than with one fault per 4 KiB
    // as the parser reaches it (a 744 MB splat file: 180,000 faults).
    void* mapping = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, file.fd, 0);
    if (mapping != MAP_FAILED) {
      mapping_ = mapping;
      // The parsers read front to back.
      ::madvise(mapping_, size_, MADV_SEQUENTIAL);
      return;
    }
    size_ = 0;  // fall through to reading
  }

  constexpr std::size_t chunk = 1 << 16;
  for (;;) {
    const std::size_t used = buffer_.size();
    buffer_.resize(used + chunk);
    const ::ssize_t got = ::read(file.fd, buffer_.data() + used, chunk);
    if (got < 0) {
      if (errno == EINTR) {
        buffer_.resize(used);
        continue;
      }
      fail(path, "cannot read", errno);
    }
    buffer_.resize(used + static_cast<std::size_t>(got));
    if (got == 0) break;
  }
}

MappedFile::~MappedFile() {
  if (mapping_ != nullptr) ::munmap(mapping_, size_);
}

std::span<const std::byte> MappedFile::bytes() const {
  if (mapping_ != nullptr) return {static_cast<const std::byte*>(mapping_), size_};
  return buffer_;
}

}  // namespace probedeform::io::detail
