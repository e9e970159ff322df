#pragma once
// Moving a point grid's points into the voxels of their new positions: what
// openvdb::points::movePoints does, for a flat array of deformed positions. Ours makes one
// pass to find every point's voxel, a counting sort to order each new leaf by voxel, and
// then copies the attributes one at a time, releasing each old array once it is copied,
// so the old and new trees are never both whole in memory. movePoints builds the new tree
// beside the old one, calls the deformer twice per point and sorts per leaf: at 10M points
// it took 2.8-3.4 s and a full second copy of the attributes here.
//
// Internal to src/vdb.
#include <functional>
#include <span>

#include "vdb/vdb_grid_access.hpp"

namespace probedeform::vdb {

// Moves the points of `view` to `xyz` (world space, 3 doubles per point, in the view's
// order) and replaces the grid's tree. P is written relative to each point's new voxel, at
// the nearest code of a fixed-point codec, so a point that does not move keeps its code.
// Points keep their order within a voxel; every other attribute (groups and strings
// included) is copied bit for bit, and arrays that were uniform in every leaf with a codec
// that round-trips exactly are uniform again. `release`, if given, is called as soon as
// `xyz` is no longer read (P is written before the other attributes are copied). With
// `overwrite_xyz` the memory of `xyz` (which the caller owns and must not read again) holds
// the new offsets in voxels and its unused half goes back to the system, so the positions
// and what replaces them are never both whole in memory. `view` is stale afterwards.
void rebucket_points(PointGridView& view, std::span<const double> xyz, const std::function<void()>& release = {},
                     bool overwrite_xyz = false);

}  // namespace probedeform::vdb
