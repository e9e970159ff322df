#include "vdb/file_grid_order.hpp"

namespace probedeform::vdb {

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
