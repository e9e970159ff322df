#pragma once
// Reading and writing one point grid's attributes as flat arrays of doubles, in the order
// of openvdb::points::pointOffsets (leaf by leaf, index by index), and summarising a grid
// for `info`. Internal to src/vdb.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/points/PointDataGrid.h>

#include "io/scalar_type.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {

// One point grid and where its points sit in the file's point order.
struct PointGridView {
  using Leaf = openvdb::points::PointDataTree::LeafNodeType;
  openvdb::points::PointDataGrid::Ptr grid;
  std::vector<Leaf*> leaves;              // in LeafManager order, the order of pointOffsets
  std::vector<openvdb::Index64> offsets;  // cumulative point count per leaf (pointOffsets)
  std::uint64_t start = 0;                // index of the grid's first point in the file
  std::uint64_t count = 0;

  explicit PointGridView(openvdb::points::PointDataGrid::Ptr grid);
};

// One scalar of a grid as the PointFile shows it (see vdb_names.hpp).
struct ScalarSlot {
  std::string name;       // "vx", "Cd_y", "orient[2]", "group:left", "id"
  io::ScalarType type;    // what one element is shown as
  std::string attribute;  // the grid attribute, or the group
  bool is_group = false;
  unsigned stride_index = 0;  // which of a strided array's values
  unsigned element = 0;       // which element of a multi-element value
};

// Every scalar of `grid`, in descriptor order, groups last. Strings and variable-length
// arrays have none.
std::vector<ScalarSlot> scalar_slots(const openvdb::points::PointDataGrid& grid);
std::optional<ScalarSlot> find_slot(const openvdb::points::PointDataGrid& grid, std::string_view name);
// The attributes scalar_slots skips: strings, variable-length arrays.
std::vector<std::string> attributes_without_scalars(const openvdb::points::PointDataGrid& grid);

// Whether `name` is a stride-1 vec3s/vec3d/vec3i attribute of `grid`.
bool has_vec3_attribute(const openvdb::points::PointDataGrid& grid, const std::string& name);

// The grid's points [begin, begin + count) (indices within the grid), where count is
// out.size() for scalars and out.size() / 3 for 3-vectors.
void gather_scalar(const PointGridView& view, const ScalarSlot& slot, std::uint64_t begin, std::span<double> out);
void scatter_scalar(PointGridView& view, const ScalarSlot& slot, std::uint64_t begin, std::span<const double> values);
void gather_positions(const PointGridView& view, std::uint64_t begin, std::span<double> xyz);  // world space
void gather_vec3(const PointGridView& view, const std::string& name, std::uint64_t begin, std::span<double> xyz);
void scatter_vec3(PointGridView& view, const std::string& name, std::uint64_t begin, std::span<const double> xyz);

GridSummary summarise_grid(const openvdb::GridBase& grid);

}  // namespace probedeform::vdb
