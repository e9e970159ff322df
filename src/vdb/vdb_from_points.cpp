// VdbPointFile::from_points: a PointDataGrid built from any point file, for `convert`.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointGroup.h>
#include <openvdb/tools/PointIndexGrid.h>

#include "util/error.hpp"
#include "vdb/vdb_file_content.hpp"
#include "vdb/vdb_names.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform::vdb {

namespace {

using openvdb::points::PointAttributeVector;
using openvdb::points::PointDataGrid;
using openvdb::tools::PointIndexGrid;

constexpr int kPointsPerVoxel = 8;  // Houdini's and vdb_tool's default

template <class F>
void visit_codec(PositionCodec codec, F&& f) {
  using namespace openvdb::points;
  switch (codec) {
    case PositionCodec::Null: return f(NullCodec{});
    case PositionCodec::Fixed16: return f(FixedPointCodec<false>{});
    case PositionCodec::Fixed8: return f(FixedPointCodec<true>{});
    case PositionCodec::Truncate: break;
  }
  f(TruncateCodec{});
}

// The attributes of the new grid: 3-vectors from their three spellings, groups from
// group:NAME, the rest scalars.
struct Plan {
  std::vector<std::string> vectors;  // in the source's order
  std::vector<std::string> groups;
  std::vector<io::AttributeInfo> scalars;
};

Plan plan_attributes(const io::PointFile& source, std::string_view source_name) {
  const auto attributes = source.attributes();
  std::map<std::string, io::AttributeInfo> by_name;
  for (const auto& a : attributes) by_name.emplace(a.name, a);
  Plan plan;
  std::set<std::string> used{"x", "y", "z"};
  for (const auto& a : attributes) {
    if (used.count(a.name)) continue;
    if (a.is_list) {
      throw InputError(std::string(source_name) + ": attribute '" + a.name +
                       "' is a list, which an OpenVDB point grid cannot hold");
    }
    if (a.name.rfind(kGroupPrefix, 0) == 0 && a.type != io::ScalarType::Float32 && a.type != io::ScalarType::Float64) {
      plan.groups.push_back(a.name.substr(kGroupPrefix.size()));
      used.insert(a.name);
      continue;
    }
    const auto component = as_vector_component(a.name);
    if (component && component->vector != "P") {
      const auto names = vector_component_names(component->vector);
      const bool complete = std::all_of(names.begin(), names.end(), [&](const std::string& n) {
        const auto it = by_name.find(n);
        return it != by_name.end() && !it->second.is_list && it->second.type == a.type && !used.count(n);
      });
      const bool storable = a.type == io::ScalarType::Float32 || a.type == io::ScalarType::Float64 ||
                            a.type == io::ScalarType::Int32;
      if (complete && storable) {
        plan.vectors.push_back(component->vector);
        used.insert(names.begin(), names.end());
        continue;
      }
    }
    if (a.name == "P") {
      throw InputError(std::string(source_name) + ": attribute 'P' would collide with OpenVDB's positions");
    }
    plan.scalars.push_back(a);
    used.insert(a.name);
  }
  return plan;
}

template <class T>
std::vector<T> values_as(std::span<const double> values) {
  std::vector<T> out(values.size());
  std::transform(values.begin(), values.end(), out.begin(), [](double v) { return static_cast<T>(v); });
  return out;
}

template <class T>
void add_attribute(PointDataGrid& grid, const PointIndexGrid& index, const std::string& name, std::vector<T> values) {
  openvdb::points::appendAttribute<T>(grid.tree(), name);
  openvdb::points::populateAttribute(grid.tree(), index.tree(), name, PointAttributeVector<T>(values));
}

void add_scalar(PointDataGrid& grid, const PointIndexGrid& index, const io::AttributeInfo& info,
                std::span<const double> values) {
  // OpenVDB has no unsigned integers: each widens to the next signed type.
  switch (info.type) {
    case io::ScalarType::Int8: return add_attribute(grid, index, info.name, values_as<std::int8_t>(values));
    case io::ScalarType::UInt8:
    case io::ScalarType::Int16: return add_attribute(grid, index, info.name, values_as<std::int16_t>(values));
    case io::ScalarType::UInt16:
    case io::ScalarType::Int32: return add_attribute(grid, index, info.name, values_as<std::int32_t>(values));
    case io::ScalarType::UInt32: return add_attribute(grid, index, info.name, values_as<std::int64_t>(values));
    case io::ScalarType::Float32: return add_attribute(grid, index, info.name, values_as<float>(values));
    case io::ScalarType::Float64: break;
  }
  add_attribute(grid, index, info.name, std::vector<double>(values.begin(), values.end()));
}

template <class T>
std::vector<openvdb::math::Vec3<T>> vectors_as(std::span<const double> xyz) {
  std::vector<openvdb::math::Vec3<T>> out(xyz.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = {static_cast<T>(xyz[3 * i]), static_cast<T>(xyz[3 * i + 1]), static_cast<T>(xyz[3 * i + 2])};
  }
  return out;
}

void add_vector(PointDataGrid& grid, const PointIndexGrid& index, const std::string& name, io::ScalarType type,
                std::span<const double> xyz) {
  if (type == io::ScalarType::Float32) return add_attribute(grid, index, name, vectors_as<float>(xyz));
  if (type == io::ScalarType::Float64) return add_attribute(grid, index, name, vectors_as<double>(xyz));
  add_attribute(grid, index, name, vectors_as<std::int32_t>(xyz));
}

}  // namespace

std::unique_ptr<VdbPointFile> VdbPointFile::from_points(const io::PointFile& source, std::string_view source_name,
                                                        std::optional<double> voxel_size, PositionCodec codec) {
  openvdb::initialize();
  if (voxel_size && !(std::isfinite(*voxel_size) && *voxel_size > 0.0)) {
    throw InputError(std::string(source_name) + ": the voxel size must be a positive number, got " +
                     std::to_string(*voxel_size));
  }
  const Plan plan = plan_attributes(source, source_name);
  const std::vector<openvdb::Vec3d> positions = vectors_as<double>(source.read_vec3({"x", "y", "z"}));
  const PointAttributeVector<openvdb::Vec3d> position_wrapper(positions);
  double voxel = voxel_size.value_or(0.0);
  if (!voxel_size) {
    voxel = openvdb::points::computeVoxelSize(position_wrapper, kPointsPerVoxel);
    if (!(voxel > 0.0)) voxel = 1.0;  // one point, or all in one place
  }
  const auto transform = openvdb::math::Transform::createLinearTransform(voxel);
  const auto index = openvdb::tools::createPointIndexGrid<PointIndexGrid>(position_wrapper, *transform);
  PointDataGrid::Ptr grid;
  visit_codec(codec, [&](auto codec_type) {
    grid = openvdb::points::createPointDataGrid<decltype(codec_type), PointDataGrid>(*index, position_wrapper,
                                                                                     *transform);
  });
  grid->setName("points");
  const auto attributes = source.attributes();
  for (const std::string& vector : plan.vectors) {
    const auto names = vector_component_names(vector);
    const auto info = std::find_if(attributes.begin(), attributes.end(), [&](const auto& a) { return a.name == names[0]; });
    add_vector(*grid, *index, vector, info->type, source.read_vec3(names));
  }
  for (const io::AttributeInfo& scalar : plan.scalars) add_scalar(*grid, *index, scalar, source.read_scalar(scalar.name));
  for (const std::string& group : plan.groups) {
    const std::vector<double> members = source.read_scalar(std::string(kGroupPrefix) + group);
    std::vector<short> membership(members.size());
    std::transform(members.begin(), members.end(), membership.begin(), [](double m) { return short(m != 0.0); });
    openvdb::points::appendGroup(grid->tree(), group);
    openvdb::points::setGroup(grid->tree(), index->tree(), membership, group);
  }
  auto content = std::make_unique<Content>();
  content->source = std::string(source_name);
  content->grids.push_back(grid);
  content->metadata = std::make_shared<openvdb::MetaMap>();
  content->index();
  return std::unique_ptr<VdbPointFile>(new VdbPointFile(std::move(content)));
}

}  // namespace probedeform::vdb
