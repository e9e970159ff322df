#pragma once
// openvdb::io::File::getGrids() returns a file's grids sorted by name (it walks a name
// map), but a file's grid order is part of what we must write back. This reads the order
// from the file's grid descriptors, which also say where the file should end: OpenVDB
// reads attribute data lazily, so a truncated file would otherwise fail long after loading. Internal to src/vdb.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

namespace probedeform::vdb {

// What the header of a .vdb file says about its grids: their names in the order they are
// stored, and the byte where the last one ends. Empty (0) when the header cannot say (a
// file written to a stream has no grid offsets; an old file version).
struct GridLayout {
  std::vector<std::string> names;
  std::int64_t end = 0;
};
GridLayout read_grid_layout(const std::filesystem::path& path);

// `grids` reordered to follow `names` (grids of equal names keep their relative order);
// grids `names` does not mention go last.
openvdb::GridPtrVec in_order(openvdb::GridPtrVec grids, const std::vector<std::string>& names);

}  // namespace probedeform::vdb
