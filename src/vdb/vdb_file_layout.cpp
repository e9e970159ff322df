#include "vdb/vdb_file_layout.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <limits>
#include <string_view>
#include <system_error>
#include <utility>

#include <openvdb/version.h>

#include "util/error.hpp"

namespace probedeform::vdb {
namespace {

// The oldest file format read: the UUID as 36 characters, per-grid compression flags
// (OpenVDB 3 and later write 222 or newer).
constexpr std::uint32_t kOldestFileVersion = openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION;
constexpr std::size_t kUuidCharacters = 36;

// The bytes each fixed-size metadata type OpenVDB registers stores: it reads that many
// whatever the stored size says, so a stored size that differs would shift every later
// read (and let a garbage length through).
std::size_t fixed_metadata_size(std::string_view type) {
  static constexpr std::array<std::pair<std::string_view, std::size_t>, 16> kSizes = {{
      {"bool", 1},
      {"int32", 4},
      {"int64", 8},
      {"float", 4},
      {"double", 8},
      {"vec2i", 8},
      {"vec2s", 8},
      {"vec2d", 16},
      {"vec3i", 12},
      {"vec3s", 12},
      {"vec3d", 24},
      {"vec4i", 16},
      {"vec4s", 16},
      {"vec4d", 32},
      {"mat4s", 64},
      {"mat4d", 128},
  }};
  for (const auto& [name, size] : kSizes) {
    if (name == type) return size;
  }
  return 0;  // strings, delayed-load tables and types OpenVDB does not know: any size
}

// The file, read field by field with every size checked against the bytes left before
// `limit_` (the end of the file, or of the part being read).
class Reader {
 public:
  Reader(const std::filesystem::path& path, std::string source)
      : in_(path, std::ios::binary), source_(std::move(source)) {
    std::error_code error;
    size_ = std::filesystem::file_size(path, error);
    if (error || !in_) throw IoError(source_ + ": cannot read: " + error.message());
    limit_ = size_;
  }

  std::uint64_t size() const { return size_; }
  std::uint64_t position() const { return position_; }

  // What is being read, for messages: "its header", "the descriptor of grid 2".
  void reading(std::string what) { what_ = std::move(what); }
  // Reads from now on must end by `limit` (at most the file's end).
  void limit(std::uint64_t limit) { limit_ = std::min(limit, size_); }

  void seek(std::uint64_t position) {
    position_ = position;
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(position));
  }

  void bytes(char* out, std::uint64_t count) {
    need(count);
    if (!in_.read(out, static_cast<std::streamsize>(count))) {
      throw IoError(source_ + ": cannot read at byte " + std::to_string(position_));
    }
    position_ += count;
  }
  void skip(std::uint64_t count) {
    need(count);
    seek(position_ + count);
  }
  template <class T>
  T value() {
    T out{};
    bytes(reinterpret_cast<char*>(&out), sizeof out);
    return out;
  }
  // OpenVDB's strings: a 32-bit length, then the characters.
  std::string string() {
    const auto length = value<std::uint32_t>();
    std::string out(std::min<std::uint64_t>(length, left()), '\0');  // the check follows
    bytes(out.data(), length);
    return out;
  }

  [[noreturn]] void fail(const std::string& what) const { throw InputError(source_ + ": " + what); }

 private:
  std::uint64_t left() const { return limit_ > position_ ? limit_ - position_ : 0; }

  void need(std::uint64_t count) const {
    if (count <= left()) return;
    if (limit_ < size_) fail("corrupt: " + what_ + " runs past its end (byte " + std::to_string(limit_) + ")");
    fail("truncated: the file ends inside " + what_ + " (byte " + std::to_string(size_) + ")");
  }

  std::ifstream in_;
  std::string source_;
  std::uint64_t size_ = 0;
  std::uint64_t limit_ = 0;
  std::uint64_t position_ = 0;
  std::string what_ = "its header";
};

// OpenVDB's delayed-load table (grid metadata "file_delayed_load"): a count, then a mask
// of `count` bytes and optionally `count` compressed sizes, each either raw (stored size
// 0) or blosc-compressed (a blosc buffer of the stored size, whose own header states it).
// OpenVDB allocates and decompresses what these fields say, so they must agree.
void check_delayed_load(Reader& in, std::uint32_t stored_bytes) {
  if (stored_bytes == 0) return;
  const std::uint64_t end = in.position() + stored_bytes;
  const auto count = in.value<std::uint32_t>();
  const auto table = [&](std::uint64_t element_size, std::uint32_t bytes) {
    if (bytes == 0) return in.skip(count * element_size);
    // blosc's header: version, version of its codec, flags, type size, then the
    // uncompressed bytes, the block size and the compressed bytes (this buffer's size).
    std::array<char, 16> header{};
    if (bytes < header.size()) in.fail("corrupt: a delayed-load table of " + std::to_string(bytes) + " bytes");
    in.bytes(header.data(), header.size());
    std::uint32_t uncompressed = 0, compressed = 0;
    std::memcpy(&uncompressed, header.data() + 4, 4);
    std::memcpy(&compressed, header.data() + 12, 4);
    if (compressed != bytes || uncompressed != count * element_size) {
      in.fail("corrupt: a delayed-load table's compressed buffer disagrees with its sizes");
    }
    in.skip(bytes - header.size());
  };
  table(1, in.value<std::uint32_t>());
  if (const auto bytes = in.value<std::uint32_t>(); bytes != std::numeric_limits<std::uint32_t>::max()) {
    table(8, bytes);
  }
  if (in.position() > end) in.fail("corrupt: a delayed-load table runs past its stored size");
  in.seek(end);
}

// MetaMap::readMeta's layout: a count, then per entry its name, its type name and its
// value (a 32-bit size, then the bytes).
void check_metadata(Reader& in) {
  const auto count = in.value<std::uint32_t>();
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string name = in.string();
    const std::string type = in.string();
    // Type names are identifiers ("string", "vec3s", "__delayedload"): anything else is a
    // misread length upstream, which OpenVDB would follow into garbage.
    if (type.empty() || !std::all_of(type.begin(), type.end(), [](char c) {
          return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
        })) {
      in.fail("corrupt: metadata '" + name + "' has no type name");
    }
    const auto stored = in.value<std::uint32_t>();
    const std::size_t fixed = fixed_metadata_size(type);
    if (fixed != 0 && stored != fixed) {
      in.fail("corrupt: metadata '" + name + "' of type " + type + " holds " + std::to_string(stored) + " bytes, not " +
              std::to_string(fixed));
    }
    if (type == "__delayedload") {
      check_delayed_load(in, stored);
    } else {
      in.skip(stored);
    }
  }
}

}  // namespace

VdbFileLayout read_vdb_file_layout(const std::filesystem::path& path) {
  Reader in(path, path.string());
  VdbFileLayout layout;
  // The magic first: a file that is no VDB at all is OpenVDB's to name.
  if (in.size() < sizeof(std::int64_t)) {
    in.fail("not a VDB file, or one cut short: " + std::to_string(in.size()) + " bytes");
  }
  if (in.value<std::int64_t>() != openvdb::OPENVDB_MAGIC) return layout;
  const auto file_version = in.value<std::uint32_t>();
  // Point caches came with OpenVDB 3; OpenVDB read an older format number (a flipped
  // byte) as a file without grids.
  if (file_version < kOldestFileVersion) {
    in.fail("file format " + std::to_string(file_version) + ", older than OpenVDB 3's (" +
            std::to_string(kOldestFileVersion) + "), which point caches need");
  }
  // OpenVDB warns of a newer format, then reads it as it knows how: a cache without points.
  if (file_version > openvdb::OPENVDB_FILE_VERSION) {
    in.fail("file format " + std::to_string(file_version) + ", newer than this OpenVDB (" +
            std::to_string(openvdb::OPENVDB_FILE_VERSION) + ") reads");
  }
  in.skip(2 * sizeof(std::uint32_t));  // the library version that wrote it
  const bool has_offsets = in.value<char>() != 0;
  // OpenVDB reads the UUID with a formatted read, which on a bad character fails the
  // stream for every read after it: the file then read as one without grids.
  std::array<char, kUuidCharacters> uuid{};
  in.bytes(uuid.data(), uuid.size());
  for (std::size_t i = 0; i < uuid.size(); ++i) {
    const char c = uuid[i];
    const bool hyphen = i == 8 || i == 13 || i == 18 || i == 23;
    const bool hex = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
    if (hyphen ? c != '-' : !hex) in.fail("corrupt: its UUID is not 36 hexadecimal digits and hyphens");
  }
  in.reading("its metadata");
  check_metadata(in);
  if (!has_offsets) return layout;

  in.reading("its grid count");
  const auto count = in.value<std::int32_t>();
  if (count < 0) in.fail("corrupt: a grid count of " + std::to_string(count));
  std::uint64_t last_end = 0;
  for (std::int32_t i = 0; i < count; ++i) {
    const std::string ordinal = "grid " + std::to_string(i + 1) + " of " + std::to_string(count);
    in.reading("the descriptor of " + ordinal);
    std::string name = in.string();
    name = name.substr(0, name.find('\x1e'));  // OpenVDB's suffix for a repeated name
    in.string();                               // its type
    in.string();                               // the grid it instances, if any
    const auto grid = in.value<std::int64_t>();
    const auto block = in.value<std::int64_t>();
    const auto end = in.value<std::int64_t>();
    if (!(static_cast<std::int64_t>(in.position()) <= grid && grid <= block && block <= end)) {
      in.fail("corrupt: the descriptor of " + ordinal + " ('" + name + "') has its positions out of order");
    }
    if (static_cast<std::uint64_t>(end) > in.size()) {
      in.fail("truncated: grid '" + name + "' ends at byte " + std::to_string(end) + " of " +
              std::to_string(in.size()));
    }
    // The grid's compression flags, metadata and transform type precede its tree.
    in.seek(static_cast<std::uint64_t>(grid));
    in.limit(static_cast<std::uint64_t>(end));
    in.reading("the metadata of grid '" + name + "'");
    in.skip(sizeof(std::uint32_t));
    check_metadata(in);
    in.reading("the transform of grid '" + name + "'");
    in.string();
    in.limit(in.size());
    in.seek(static_cast<std::uint64_t>(end));
    layout.names.push_back(std::move(name));
    last_end = static_cast<std::uint64_t>(end);
  }
  // io::File ends the file with its last grid: bytes after it mean the header was misread
  // (a flipped length can make the metadata swallow the descriptors and leave a count of 0).
  const std::uint64_t end = count == 0 ? in.position() : last_end;
  if (end != in.size()) {
    in.fail("corrupt: " + std::to_string(in.size() - end) + " bytes after the last of its " + std::to_string(count) +
            " grids");
  }
  return layout;
}

}  // namespace probedeform::vdb
