#pragma once
// What a VdbPointFile holds: every grid of the file, its metadata, and the point grids'
// place in the file's point order. Internal to src/vdb.
#include <memory>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>

#include "vdb/vdb_grid_access.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {

struct VdbPointFile::Content {
  std::string source;  // the path read, for messages
  openvdb::GridPtrVec grids;
  openvdb::MetaMap::Ptr metadata;
  std::vector<PointGridView> points;  // the point grids, in file order
  std::uint64_t point_count = 0;

  // Finds the point grids and their point offsets again (after reading or moving).
  void index() {
    points.clear();
    point_count = 0;
    for (const auto& base : grids) {
      auto grid = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(base);
      if (!grid) continue;
      PointGridView view(grid);
      view.start = point_count;
      point_count += view.count;
      points.push_back(std::move(view));
    }
  }

  std::unique_ptr<Content> copy() const {
    auto out = std::make_unique<Content>();
    out->source = source;
    out->metadata = std::make_shared<openvdb::MetaMap>(*metadata);
    for (const auto& grid : grids) out->grids.push_back(grid->deepCopyGrid());
    out->index();
    return out;
  }
};

}  // namespace probedeform::vdb
