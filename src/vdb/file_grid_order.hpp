#pragma once
// The order of the grids in a file's header, which we must write back as it was read:
// openvdb::io::File::getGrids() returns them sorted by name (it walks a name map), so the
// order comes from the file's grid descriptors (vdb/vdb_file_layout.hpp). Internal to src/vdb.
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

namespace probedeform::vdb {

// `grids` reordered to follow `names` (grids of equal names keep their relative order);
// grids `names` does not mention go last.
openvdb::GridPtrVec in_order(openvdb::GridPtrVec grids, const std::vector<std::string>& names);

}  // namespace probedeform::vdb
