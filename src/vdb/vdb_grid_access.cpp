#include "vdb/vdb_grid_access.hpp"

#include <algorithm>
#include <cassert>
#include <limits>
#include <map>

#include <openvdb/points/AttributeGroup.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "vdb/vdb_names.hpp"
#include "vdb/vdb_value_types.hpp"

namespace probedeform::vdb {

using openvdb::Index;
using openvdb::points::AttributeHandle;
using openvdb::points::AttributeWriteHandle;
using openvdb::points::PointDataGrid;
using openvdb::points::PointDataTree;
using PointLeaf = PointDataTree::LeafNodeType;

namespace {

constexpr std::string_view kGroupCodec = "grp";
constexpr std::string_view kStringCodec = "str";

// Calls f(leaf, first, low, high) for every leaf holding points of [begin, end) (indices
// within the grid), in parallel: the leaf's points low..high-1 are points first+low ..
// first+high-1 of the grid.
template <class F>
void for_each_leaf_in(const PointGridView& view, std::uint64_t begin, std::uint64_t end, F&& f) {
  if (begin >= end) return;
  const auto& offsets = view.offsets;
  // The first leaf whose end offset is past `begin`, and the first past `end - 1`.
  const std::size_t first_leaf = std::upper_bound(offsets.begin(), offsets.end(), begin) - offsets.begin();
  const std::size_t last_leaf = std::upper_bound(offsets.begin(), offsets.end(), end - 1) - offsets.begin();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(first_leaf, last_leaf + 1), [&](const auto& range) {
    for (std::size_t l = range.begin(); l != range.end(); ++l) {
      const std::uint64_t first = l == 0 ? 0 : offsets[l - 1];
      const Index low = static_cast<Index>(std::max(begin, first) - first);
      const Index high = static_cast<Index>(std::min(end, offsets[l]) - first);
      f(*view.leaves[l], first, low, high);
    }
  });
}

// The descriptor's attribute names by position (its map is sorted by name).
std::vector<std::string> names_in_order(const openvdb::points::AttributeSet::Descriptor& descriptor) {
  std::vector<std::string> names(descriptor.size());
  for (const auto& [name, position] : descriptor.map()) names[position] = name;
  return names;
}

// The group names by their bit offset.
std::vector<std::string> groups_in_order(const openvdb::points::AttributeSet::Descriptor& descriptor) {
  std::vector<std::pair<std::size_t, std::string>> by_offset;
  for (const auto& [name, offset] : descriptor.groupMap()) by_offset.emplace_back(offset, name);
  std::sort(by_offset.begin(), by_offset.end());
  std::vector<std::string> names;
  for (auto& entry : by_offset) names.push_back(std::move(entry.second));
  return names;
}

bool has_scalars(const openvdb::NamePair& type, const openvdb::points::AttributeArray& array) {
  if (type.second == kGroupCodec || type.second == kStringCodec || !array.hasConstantStride()) return false;
  return visit_value_type(type.first, [](auto) {});
}

// The name a PointFile gives element `element` of value `stride_index` of attribute `name`.
std::string slot_name(const std::string& name, unsigned stride, unsigned stride_index, unsigned elements,
                      unsigned element) {
  const std::string base = stride > 1 ? array_element_name(name, stride_index) : name;
  switch (elements) {
    case 3:
      return vector_component_names(base)[element];
    case 4:
      return quaternion_component_names(base)[element];
    case 9:
      return matrix_component_names(base, 3)[element];
    case 16:
      return matrix_component_names(base, 4)[element];
    default:
      return base;
  }
}

template <class F>
void visit_vec3_type(std::string_view type, F&& f) {
  if (type == "vec3s") return f(openvdb::Vec3f{});
  if (type == "vec3d") return f(openvdb::Vec3d{});
  assert(type == "vec3i");
  f(openvdb::Vec3i{});
}

}  // namespace

PointGridView::PointGridView(PointDataGrid::Ptr points) : grid(std::move(points)) {
  count = openvdb::points::pointOffsets(offsets, grid->constTree());
  openvdb::tree::LeafManager<PointDataTree> manager(grid->tree());
  leaves.reserve(manager.leafCount());
  for (std::size_t l = 0; l < manager.leafCount(); ++l) leaves.push_back(&manager.leaf(l));
}

std::vector<ScalarSlot> scalar_slots(const PointDataGrid& grid) {
  std::vector<ScalarSlot> slots;
  const auto leaf = grid.constTree().cbeginLeaf();
  if (!leaf) return slots;  // the descriptor lives in the leaves
  const auto& set = leaf->attributeSet();
  const auto& descriptor = set.descriptor();
  const auto names = names_in_order(descriptor);
  for (std::size_t position = 0; position < names.size(); ++position) {
    const auto& type = descriptor.type(position);
    const auto& array = *set.getConst(position);
    if (!has_scalars(type, array)) continue;
    const unsigned stride = array.stride();
    visit_value_type(type.first, [&](auto value) {
      using T = decltype(value);
      constexpr unsigned elements = ValueElements<T>::count;
      for (unsigned s = 0; s < stride; ++s) {
        for (unsigned e = 0; e < elements; ++e) {
          slots.push_back({slot_name(names[position], stride, s, elements, e), element_scalar_type<T>(),
                           names[position], false, s, e});
        }
      }
    });
  }
  for (const std::string& group : groups_in_order(descriptor)) {
    slots.push_back({std::string(kGroupPrefix) + group, io::ScalarType::UInt8, group, true, 0, 0});
  }
  return slots;
}

std::optional<ScalarSlot> find_slot(const PointDataGrid& grid, std::string_view name) {
  for (ScalarSlot& slot : scalar_slots(grid)) {
    if (slot.name == name) return std::move(slot);
  }
  return std::nullopt;
}

std::vector<std::string> attributes_without_scalars(const PointDataGrid& grid) {
  std::vector<std::string> out;
  const auto leaf = grid.constTree().cbeginLeaf();
  if (!leaf) return out;
  const auto& set = leaf->attributeSet();
  const auto names = names_in_order(set.descriptor());
  for (std::size_t position = 0; position < names.size(); ++position) {
    const auto& type = set.descriptor().type(position);
    if (type.second != kGroupCodec && !has_scalars(type, *set.getConst(position))) out.push_back(names[position]);
  }
  return out;
}

bool has_vec3_attribute(const PointDataGrid& grid, const std::string& name) {
  const auto leaf = grid.constTree().cbeginLeaf();
  if (!leaf) return false;
  const auto& set = leaf->attributeSet();
  const std::size_t position = set.find(name);
  if (position == openvdb::points::AttributeSet::INVALID_POS) return false;
  const std::string& type = set.descriptor().type(position).first;
  return (type == "vec3s" || type == "vec3d" || type == "vec3i") && set.getConst(position)->stride() == 1 &&
         set.getConst(position)->hasConstantStride();
}

namespace {

// The leaf's points low..high-1 in world space, voxel by voxel (a voxel's value is the end
// of its points), into out[3 * (i - low)...]. `Handle` decodes P: one of a known codec
// decodes inline, the generic one through a function pointer per point.
template <class Handle>
void leaf_positions(const PointLeaf& leaf, const Handle& positions, const openvdb::math::Transform& transform,
                    Index low, Index high, double* out) {
  Index start = 0;
  for (Index voxel = 0; voxel < PointLeaf::SIZE; ++voxel) {
    const Index end = leaf.getValue(voxel);
    const Index from = std::max(start, low), to = std::min(end, high);
    if (from < to) {
      const openvdb::Vec3d ijk = leaf.offsetToGlobalCoord(voxel).asVec3d();
      for (Index i = from; i < to; ++i) {
        const openvdb::Vec3d world = transform.indexToWorld(openvdb::Vec3d(positions.get(i)) + ijk);
        double* at = out + 3 * (i - low);
        at[0] = world[0];
        at[1] = world[1];
        at[2] = world[2];
      }
    }
    start = end;
  }
}

}  // namespace

void gather_positions(const PointGridView& view, std::uint64_t begin, std::span<double> xyz) {
  using openvdb::points::FixedPointCodec;
  using openvdb::points::NullCodec;
  using openvdb::points::TypedAttributeArray;
  const openvdb::math::Transform& transform = view.grid->constTransform();
  for_each_leaf_in(
      view, begin, begin + xyz.size() / 3, [&](const PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
        const auto& array = leaf.constAttributeArray("P");
        double* out = &xyz[3 * (first + low - begin)];
        if (array.isType<TypedAttributeArray<openvdb::Vec3f, FixedPointCodec<false>>>()) {
          leaf_positions(leaf, AttributeHandle<openvdb::Vec3f, FixedPointCodec<false>>(array), transform, low, high,
                         out);
        } else if (array.isType<TypedAttributeArray<openvdb::Vec3f, NullCodec>>()) {
          leaf_positions(leaf, AttributeHandle<openvdb::Vec3f, NullCodec>(array), transform, low, high, out);
        } else {
          leaf_positions(leaf, AttributeHandle<openvdb::Vec3f>(array), transform, low, high, out);
        }
      });
}

void gather_scalar(const PointGridView& view, const ScalarSlot& slot, std::uint64_t begin, std::span<double> out) {
  const std::uint64_t end = begin + out.size();
  if (slot.attribute == "P" && !slot.is_group) {
    std::vector<double> xyz(3 * out.size());
    gather_positions(view, begin, xyz);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = xyz[3 * i + slot.element];
    return;
  }
  if (slot.is_group) {
    for_each_leaf_in(view, begin, end, [&](const PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
      const auto handle = leaf.groupHandle(slot.attribute);
      for (Index i = low; i < high; ++i) out[first + i - begin] = handle.get(i) ? 1.0 : 0.0;
    });
    return;
  }
  const auto& descriptor = view.leaves.front()->attributeSet().descriptor();
  visit_value_type(descriptor.valueType(descriptor.find(slot.attribute)), [&](auto value) {
    using T = decltype(value);
    for_each_leaf_in(view, begin, end, [&](const PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
      AttributeHandle<T> handle(leaf.constAttributeArray(slot.attribute));
      for (Index i = low; i < high; ++i) {
        out[first + i - begin] = ValueElements<T>::get(handle.get(i, slot.stride_index), slot.element);
      }
    });
  });
}

void scatter_scalar(PointGridView& view, const ScalarSlot& slot, std::uint64_t begin, std::span<const double> values) {
  assert(slot.attribute != "P" || slot.is_group);  // positions move the points instead
  const std::uint64_t end = begin + values.size();
  if (slot.is_group) {
    for_each_leaf_in(view, begin, end, [&](PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
      auto handle = leaf.groupWriteHandle(slot.attribute);
      for (Index i = low; i < high; ++i) handle.set(i, values[first + i - begin] != 0.0);
    });
    return;
  }
  const auto& descriptor = view.leaves.front()->attributeSet().descriptor();
  visit_value_type(descriptor.valueType(descriptor.find(slot.attribute)), [&](auto prototype) {
    using T = decltype(prototype);
    for_each_leaf_in(view, begin, end, [&](PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
      AttributeWriteHandle<T> handle(leaf.attributeArray(slot.attribute));
      for (Index i = low; i < high; ++i) {
        T value = handle.get(i, slot.stride_index);
        ValueElements<T>::set(value, slot.element, values[first + i - begin]);
        handle.set(i, slot.stride_index, value);
      }
    });
  });
}

void gather_vec3(const PointGridView& view, const std::string& name, std::uint64_t begin, std::span<double> xyz) {
  const auto& descriptor = view.leaves.front()->attributeSet().descriptor();
  visit_vec3_type(descriptor.valueType(descriptor.find(name)), [&](auto prototype) {
    using T = decltype(prototype);
    for_each_leaf_in(view, begin, begin + xyz.size() / 3,
                     [&](const PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
                       AttributeHandle<T> handle(leaf.constAttributeArray(name));
                       for (Index i = low; i < high; ++i) {
                         const T value = handle.get(i);
                         double* out = &xyz[3 * (first + i - begin)];
                         for (unsigned axis = 0; axis < 3; ++axis) out[axis] = static_cast<double>(value[axis]);
                       }
                     });
  });
}

void scatter_vec3(PointGridView& view, const std::string& name, std::uint64_t begin, std::span<const double> xyz) {
  const auto& descriptor = view.leaves.front()->attributeSet().descriptor();
  visit_vec3_type(descriptor.valueType(descriptor.find(name)), [&](auto prototype) {
    using T = decltype(prototype);
    for_each_leaf_in(view, begin, begin + xyz.size() / 3,
                     [&](PointLeaf& leaf, std::uint64_t first, Index low, Index high) {
                       AttributeWriteHandle<T> handle(leaf.attributeArray(name));
                       for (Index i = low; i < high; ++i) {
                         T value;
                         const double* in = &xyz[3 * (first + i - begin)];
                         for (unsigned axis = 0; axis < 3; ++axis) ValueElements<T>::set(value, axis, in[axis]);
                         handle.set(i, value);
                       }
                     });
  });
}

namespace {

std::vector<AttributeSummary> summarise_attributes(const PointDataTree& tree) {
  std::vector<AttributeSummary> out;
  const auto first = tree.cbeginLeaf();
  if (!first) return out;
  const auto& descriptor = first->attributeSet().descriptor();
  const auto names = names_in_order(descriptor);
  for (std::size_t position = 0; position < names.size(); ++position) {
    const auto& type = descriptor.type(position);
    if (type.second == kGroupCodec) continue;  // listed as groups
    const auto& array = *first->attributeSet().getConst(position);
    AttributeSummary summary{names[position], type.second == kStringCodec ? "string" : type.first, type.second,
                             array.hasConstantStride() ? array.stride() : 0u, true};
    for (auto leaf = tree.cbeginLeaf(); leaf && summary.uniform; ++leaf) {
      summary.uniform = leaf->attributeSet().getConst(position)->isUniform();
    }
    out.push_back(std::move(summary));
  }
  return out;
}

}  // namespace

GridSummary summarise_grid(const openvdb::GridBase& base) {
  GridSummary summary;
  summary.name = base.getName();
  summary.type = base.type();
  summary.voxel_size = base.constTransform().voxelSize()[0];
  summary.active_voxels = base.activeVoxelCount();
  summary.leaf_count = base.baseTree().leafCount();
  const auto* points = dynamic_cast<const PointDataGrid*>(&base);
  if (!points) {
    const openvdb::CoordBBox box = base.evalActiveVoxelBoundingBox();
    if (!box.empty()) {
      summary.empty = false;
      const openvdb::Vec3d low = box.min().asVec3d() - openvdb::Vec3d(0.5),
                           high = box.max().asVec3d() + openvdb::Vec3d(0.5);
      summary.min = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                     std::numeric_limits<double>::max()};
      summary.max = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest(),
                     std::numeric_limits<double>::lowest()};
      for (int corner = 0; corner < 8; ++corner) {
        const openvdb::Vec3d index(corner & 1 ? high[0] : low[0], corner & 2 ? high[1] : low[1],
                                   corner & 4 ? high[2] : low[2]);
        const openvdb::Vec3d world = base.constTransform().indexToWorld(index);
        for (int axis = 0; axis < 3; ++axis) {
          summary.min[axis] = std::min(summary.min[axis], world[axis]);
          summary.max[axis] = std::max(summary.max[axis], world[axis]);
        }
      }
    }
    return summary;
  }
  summary.is_points = true;
  const PointGridView view(std::const_pointer_cast<PointDataGrid>(  // shares the tree; only read
      openvdb::gridConstPtrCast<PointDataGrid>(points->copyGrid())));
  summary.point_count = view.count;
  summary.attributes = summarise_attributes(points->constTree());
  if (const auto leaf = points->constTree().cbeginLeaf())
    summary.groups = groups_in_order(leaf->attributeSet().descriptor());
  if (view.count > 0) {
    std::vector<double> xyz(3 * view.count);
    gather_positions(view, 0, xyz);
    summary.empty = false;
    for (int axis = 0; axis < 3; ++axis) {
      summary.min[axis] = std::numeric_limits<double>::max();
      summary.max[axis] = std::numeric_limits<double>::lowest();
    }
    for (std::size_t i = 0; i < xyz.size(); ++i) {
      summary.min[i % 3] = std::min(summary.min[i % 3], xyz[i]);
      summary.max[i % 3] = std::max(summary.max[i % 3], xyz[i]);
    }
  }
  return summary;
}

}  // namespace probedeform::vdb
