#pragma once
// A small tmpfs mounted over a folder for a test's life: the only honest full disk (and,
// remounted read-only, the only honest read-only folder for root, whom permissions do not
// stop). Needs root, as CI runs; elsewhere mounted() is false and reason() says why, for
// the test to skip with.
#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

namespace probedeform::testing {

class SmallFileSystem {
 public:
  // `size`: tmpfs's size option ("64k", "1m").
  SmallFileSystem(const std::filesystem::path& dir, const std::string& size) : dir_(dir), size_(size) {
    mounted_ = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
    if (!mounted_) reason_ = std::string("cannot mount a tmpfs (needs root): ") + std::strerror(errno);
  }
  ~SmallFileSystem() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  SmallFileSystem(const SmallFileSystem&) = delete;
  SmallFileSystem& operator=(const SmallFileSystem&) = delete;

  bool mounted() const { return mounted_; }
  const std::string& reason() const { return reason_; }
  // Makes it read-only; false (errno set) if the system refused.
  bool make_read_only() {
    return ::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, ("size=" + size_).c_str()) == 0;
  }

 private:
  std::filesystem::path dir_;
  std::string size_;
  bool mounted_ = false;
  std::string reason_;
};

}  // namespace probedeform::testing
