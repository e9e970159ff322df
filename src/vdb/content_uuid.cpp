#include "vdb/content_uuid.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>

#include "io/mapped_file.hpp"
#include "util/error.hpp"

namespace probedeform::vdb {

namespace {

// Magic number (8 bytes), file format version (4), library major and minor (4 + 4), and
// the has-grid-offsets flag (1) come before the UUID.
constexpr std::size_t kUuidOffset = 21;
constexpr std::size_t kUuidLength = 36;  // 8-4-4-4-12 hex digits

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

void stamp_content_uuid(const std::filesystem::path& path) {
  std::string uuid;
  {
    const io::detail::MappedFile file(path);
    const auto bytes = file.bytes();
    if (bytes.size() < kUuidOffset + kUuidLength) return;
    const std::string_view all(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (!looks_like_uuid(all.substr(kUuidOffset, kUuidLength))) return;
    const std::string_view rest = all.substr(kUuidOffset + kUuidLength);
    // Two 64-bit hashes: of everything after the UUID, and of its second half.
    const std::hash<std::string_view> hash;
    uuid = format_uuid(hash(rest), hash(rest.substr(rest.size() / 2)) ^ rest.size());
  }
  std::fstream out(path, std::ios::in | std::ios::out | std::ios::binary);
  out.seekp(static_cast<std::streamoff>(kUuidOffset));
  out.write(uuid.data(), static_cast<std::streamsize>(uuid.size()));
  if (!out) throw IoError(path.string() + ": cannot write: the file's UUID");
}

}  // namespace probedeform::vdb
