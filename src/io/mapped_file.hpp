#pragma once
// A whole file's bytes, read-only: memory-mapped for regular files (no copy, pages load
// as the parser touches them), read into a buffer for anything else (pipes, /dev/stdin).
#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace probedeform::io::detail {

class MappedFile {
 public:
  // Throws IoError "<path>: cannot open: <reason>" (e.g. "No such file or directory").
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const std::byte> bytes() const;

 private:
  void* mapping_ = nullptr;
  std::size_t size_ = 0;
  std::vector<std::byte> buffer_;  // when not mapped
};

}  // namespace probedeform::io::detail
