#include "vdb/grid_order.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>

#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>

namespace probedeform::vdb {

namespace {

// The oldest file format whose header we read: the UUID as 36 characters, per-grid
// compression (OpenVDB 3 and later write 222 or newer).
constexpr std::uint32_t kOldestFileVersion = 222;
constexpr std::size_t kUuidCharacters = 36;

template <class T>
bool read_value(std::istream& in, T& value) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&value), sizeof value));
}

}  // namespace

GridLayout read_grid_layout(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::int64_t magic = 0;
  std::uint32_t file_version = 0, major = 0, minor = 0;
  char has_offsets = 0;
  char uuid[kUuidCharacters];
  if (!read_value(in, magic) || magic != openvdb::OPENVDB_MAGIC || !read_value(in, file_version) ||
      file_version < kOldestFileVersion || !read_value(in, major) || !read_value(in, minor) ||
      !read_value(in, has_offsets) || !in.read(uuid, kUuidCharacters) || !has_offsets) {
    return {};
  }
  GridLayout layout;
  try {
    openvdb::io::setVersion(in, openvdb::VersionId(major, minor), file_version);
    openvdb::MetaMap().readMeta(in);
    std::int32_t count = 0;
    if (!read_value(in, count)) return {};
    for (std::int32_t i = 0; i < count; ++i) {
      openvdb::io::GridDescriptor descriptor;
      descriptor.read(in);
      layout.names.push_back(descriptor.gridName());
      layout.end = std::max(layout.end, descriptor.getEndPos());
      in.seekg(descriptor.getEndPos());
      if (!in) return {};
    }
  } catch (const openvdb::Exception&) {
    return {};  // File::open will report what is wrong with the file
  }
  return layout;
}

openvdb::GridPtrVec in_order(openvdb::GridPtrVec grids, const std::vector<std::string>& names) {
  openvdb::GridPtrVec ordered;
  for (const std::string& name : names) {
    for (auto& grid : grids) {
      if (grid && grid->getName() == name) {
        ordered.push_back(std::move(grid));
        break;
      }
    }
  }
  for (auto& grid : grids) {
    if (grid) ordered.push_back(std::move(grid));
  }
  return ordered;
}

}  // namespace probedeform::vdb
