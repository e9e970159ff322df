#include "vdb/content_uuid.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

// Header-only use of Debian's libxxhash-dev: nothing to link.
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "util/atomic_file.hpp"

namespace probedeform::vdb {

namespace {

// Magic number (8 bytes), file format version (4), library major and minor (4 + 4), and
// the has-grid-offsets flag (1) come before the UUID.
constexpr std::size_t kUuidOffset = 21;
constexpr std::size_t kUuidLength = 36;  // 8-4-4-4-12 hex digits
constexpr std::size_t kPieceBytes = std::size_t{1} << 20;

// Reads `count` bytes at `offset`; false if the file ends first.
bool read_fully(int fd, char* out, std::size_t count, off_t offset, const std::string& path) {
  while (count > 0) {
    const ssize_t n = ::pread(fd, out, count, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw_system_error(path, "cannot write", errno);
    if (n == 0) return false;
    out += n;
    count -= static_cast<std::size_t>(n);
    offset += n;
  }
  return true;
}

bool looks_like_uuid(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash ? text[i] != '-' : !std::isxdigit(static_cast<unsigned char>(text[i]))) return false;
  }
  return true;
}

std::string format_uuid(std::uint64_t high, std::uint64_t low) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string digits;
  for (std::uint64_t word : {high, low}) {
    for (int shift = 60; shift >= 0; shift -= 4) digits += kHex[(word >> shift) & 0xF];
  }
  return digits.substr(0, 8) + "-" + digits.substr(8, 4) + "-" + digits.substr(12, 4) + "-" + digits.substr(16, 4) +
         "-" + digits.substr(20);
}

}  // namespace

void stamp_content_uuid(int fd, const std::string& path) {
  char header[kUuidOffset + kUuidLength];
  if (!read_fully(fd, header, sizeof header, 0, path)) return;  // too short to hold one
  if (!looks_like_uuid(std::string_view(header + kUuidOffset, kUuidLength))) return;
  // One XXH3-128 of everything after the UUID, read in pieces: one pass at the speed of
  // the page cache (std::hash, twice over, took a quarter of a second at 200 MB).
  XXH3_state_t state;
  XXH3_128bits_reset(&state);
  std::vector<char> buffer(kPieceBytes);
  for (off_t at = kUuidOffset + kUuidLength;;) {
    const ssize_t n = ::pread(fd, buffer.data(), buffer.size(), at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw_system_error(path, "cannot write", errno);
    if (n == 0) break;
    XXH3_128bits_update(&state, buffer.data(), static_cast<std::size_t>(n));
    at += n;
  }
  const XXH128_hash_t hash = XXH3_128bits_digest(&state);
  const std::string uuid = format_uuid(hash.high64, hash.low64);
  if (::pwrite(fd, uuid.data(), uuid.size(), static_cast<off_t>(kUuidOffset)) != static_cast<ssize_t>(uuid.size())) {
    throw_system_error(path, "cannot write", errno != 0 ? errno : EIO);
  }
}

}  // namespace probedeform::vdb
