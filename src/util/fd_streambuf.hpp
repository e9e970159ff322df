#pragma once
// An output stream buffer over a POSIX file descriptor that keeps the first error the
// operating system gave (errno), so that a failed write can be reported as "No space left
// on device" rather than as a stream that merely went bad. Seekable, because OpenVDB's
// archive writer goes back to fill in each grid's offsets.
#include <streambuf>
#include <vector>

namespace probedeform {

class FdStreambuf : public std::streambuf {
 public:
  // Does not own `fd`: the caller closes it.
  explicit FdStreambuf(int fd);
  FdStreambuf(const FdStreambuf&) = delete;
  FdStreambuf& operator=(const FdStreambuf&) = delete;

  // The errno of the first write or seek that failed, 0 if none has.
  int error() const { return error_; }

 protected:
  int_type overflow(int_type c) override;
  std::streamsize xsputn(const char* data, std::streamsize count) override;
  int sync() override;
  pos_type seekoff(off_type offset, std::ios_base::seekdir direction, std::ios_base::openmode which) override;
  pos_type seekpos(pos_type position, std::ios_base::openmode which) override;

 private:
  // Writes the buffered bytes; false (and error_ set) if the system refused them.
  bool drain();
  bool write_all(const char* data, std::size_t count);

  int fd_;
  int error_ = 0;
  // 1 MiB: OpenVDB writes its attribute streams in pages of that size.
  std::vector<char> buffer_ = std::vector<char>(std::size_t{1} << 20);
};

}  // namespace probedeform
