// VdbPointFile::from_points: a PointDataGrid built from any point file, for `convert`.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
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
    case PositionCodec::Null:
      return f(NullCodec{});
    case PositionCodec::Fixed16:
      return f(FixedPointCodec<false>{});
    case PositionCodec::Fixed8:
      return f(FixedPointCodec<true>{});
    case PositionCodec::Truncate:
      break;
  }
  f(TruncateCodec{});
}

// An attribute the source spells as several scalars, stored as one OpenVDB attribute.
struct Compound {
  enum class Kind { Vector, Quaternion, Matrix, Array };
  Kind kind;
  std::string name;                     // of the OpenVDB attribute
  std::vector<std::string> components;  // the source's scalar names, in storage order
  io::ScalarType type;                  // of every component
};

// The attributes of the new grid: vectors, quaternions, matrices and arrays from their
// spellings (vdb/vdb_names.hpp; an array also from NAME[0] NAME[1] ..., which OpenVDB
// would refuse as a name), groups from group:NAME, the rest scalars.
struct Plan {
  std::vector<Compound> compounds;  // in the source's order
  std::vector<std::string> groups;
  std::vector<io::AttributeInfo> scalars;
};

bool is_float(io::ScalarType type) { return type == io::ScalarType::Float32 || type == io::ScalarType::Float64; }

bool all_digits(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

class Planner {
 public:
  Planner(const std::vector<io::AttributeInfo>& attributes) {
    for (const auto& a : attributes) by_name_.emplace(a.name, a);
  }

  bool used(const std::string& name) const { return used_.count(name) != 0; }
  void use(const std::string& name) { used_.insert(name); }

  // `names`, if every one is an unused scalar of one type (`floats`: a float type).
  std::optional<io::ScalarType> free_scalars(const std::vector<std::string>& names, bool floats) const {
    std::optional<io::ScalarType> type;
    for (const std::string& n : names) {
      const auto it = by_name_.find(n);
      if (it == by_name_.end() || it->second.is_list || used(n)) return std::nullopt;
      if (type && *type != it->second.type) return std::nullopt;
      type = it->second.type;
    }
    if (floats && type && !is_float(*type)) return std::nullopt;
    return type;
  }

  // The compound that `name` is a component of, if its spelling says one and every
  // component is there.
  std::optional<Compound> compound_of(const std::string& name) const {
    using Kind = Compound::Kind;
    const auto try_names = [&](Kind kind, const std::string& base, std::vector<std::string> names,
                               bool floats) -> std::optional<Compound> {
      const auto type = free_scalars(names, floats);
      if (!type || std::find(names.begin(), names.end(), name) == names.end()) return std::nullopt;
      return Compound{kind, base, std::move(names), *type};
    };
    const std::size_t underscore = name.rfind('_');
    const std::string base = underscore == std::string::npos ? "" : name.substr(0, underscore);
    const std::string suffix = underscore == std::string::npos ? "" : name.substr(underscore + 1);
    if (!base.empty() && suffix.size() == 1 && std::string_view("xyzw").find(suffix[0]) != std::string_view::npos) {
      const auto q = quaternion_component_names(base);
      if (auto c = try_names(Kind::Quaternion, base, {q.begin(), q.end()}, true)) return c;
    }
    if (const auto component = as_vector_component(name); component && component->vector != "P") {
      const auto v = vector_component_names(component->vector);
      const auto type = free_scalars({v.begin(), v.end()}, false);
      if (type && (is_float(*type) || *type == io::ScalarType::Int32)) {
        return Compound{Kind::Vector, component->vector, {v.begin(), v.end()}, *type};
      }
    }
    if (!base.empty() && suffix.size() == 2 && all_digits(suffix)) {
      for (unsigned size : {4u, 3u}) {
        if (auto c = try_names(Kind::Matrix, base, matrix_component_names(base, size), true)) return c;
      }
    }
    // Arrays: NAME_0 NAME_1 ... or NAME[0] NAME[1] ..., as many as there are from 0.
    std::string array_base;
    std::function<std::string(unsigned)> spelled;
    if (!base.empty() && all_digits(suffix)) {
      array_base = base;
      spelled = [base](unsigned k) { return array_element_name(base, k); };
    } else if (name.size() > 3 && name.back() == ']' && name.find('[') != std::string::npos) {
      const std::size_t open = name.rfind('[');
      if (open > 0 && all_digits(std::string_view(name).substr(open + 1, name.size() - open - 2))) {
        array_base = name.substr(0, open);
        spelled = [b = array_base](unsigned k) { return b + "[" + std::to_string(k) + "]"; };
      }
    }
    if (spelled) {
      std::vector<std::string> names;
      while (by_name_.count(spelled(static_cast<unsigned>(names.size())))) {
        names.push_back(spelled(static_cast<unsigned>(names.size())));
      }
      if (names.size() >= 2) {
        if (auto c = try_names(Kind::Array, array_base, std::move(names), false)) return c;
      }
    }
    return std::nullopt;
  }

 private:
  std::map<std::string, io::AttributeInfo> by_name_;
  std::set<std::string> used_;
};

Plan plan_attributes(const io::PointFile& source, std::string_view source_name) {
  const auto attributes = source.attributes();
  Planner planner(attributes);
  Plan plan;
  for (const char* position : {"x", "y", "z"}) planner.use(position);
  for (const auto& a : attributes) {
    if (planner.used(a.name)) continue;
    if (a.is_list) {
      throw InputError(std::string(source_name) + ": attribute '" + a.name +
                       "' is a list, which an OpenVDB point grid cannot hold");
    }
    if (a.name.rfind(kGroupPrefix, 0) == 0 && !is_float(a.type)) {
      plan.groups.push_back(a.name.substr(kGroupPrefix.size()));
      planner.use(a.name);
      continue;
    }
    if (auto compound = planner.compound_of(a.name)) {
      for (const std::string& n : compound->components) planner.use(n);
      plan.compounds.push_back(std::move(*compound));
      continue;
    }
    if (a.name == "P") {
      throw InputError(std::string(source_name) + ": attribute 'P' would collide with OpenVDB's positions");
    }
    if (a.name.find_first_of("[]") != std::string::npos) {
      throw InputError(std::string(source_name) + ": attribute '" + a.name +
                       "': OpenVDB names cannot hold brackets, and it is not one element of a whole array");
    }
    plan.scalars.push_back(a);
    planner.use(a.name);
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
    case io::ScalarType::Int8:
      return add_attribute(grid, index, info.name, values_as<std::int8_t>(values));
    case io::ScalarType::UInt8:
    case io::ScalarType::Int16:
      return add_attribute(grid, index, info.name, values_as<std::int16_t>(values));
    case io::ScalarType::UInt16:
    case io::ScalarType::Int32:
      return add_attribute(grid, index, info.name, values_as<std::int32_t>(values));
    case io::ScalarType::UInt32:
      return add_attribute(grid, index, info.name, values_as<std::int64_t>(values));
    case io::ScalarType::Float32:
      return add_attribute(grid, index, info.name, values_as<float>(values));
    case io::ScalarType::Float64:
      break;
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

template <class Q>
std::vector<Q> quaternions_as(std::span<const double> xyzw) {
  std::vector<Q> out(xyzw.size() / 4);
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (int k = 0; k < 4; ++k)
      out[i][k] = static_cast<typename Q::value_type>(xyzw[4 * i + static_cast<std::size_t>(k)]);
  }
  return out;
}

template <class M>
std::vector<M> matrices_as(std::span<const double> rows) {
  constexpr std::size_t n = std::size_t{M::size} * M::size;
  std::vector<M> out(rows.size() / n);
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t k = 0; k < n; ++k) out[i].asPointer()[k] = static_cast<typename M::value_type>(rows[n * i + k]);
  }
  return out;
}

template <class T>
void add_array(PointDataGrid& grid, const PointIndexGrid& index, const std::string& name, unsigned stride,
               std::vector<T> values) {
  openvdb::points::appendAttribute<T>(grid.tree(), name, T(), stride);
  openvdb::points::populateAttribute(grid.tree(), index.tree(), name, PointAttributeVector<T>(values, stride), stride);
}

// `values`: the components of every point, point after point.
void add_compound(PointDataGrid& grid, const PointIndexGrid& index, const Compound& c, std::span<const double> values) {
  using Kind = Compound::Kind;
  const bool single = c.type == io::ScalarType::Float32;
  switch (c.kind) {
    case Kind::Vector:
      return add_vector(grid, index, c.name, c.type, values);
    case Kind::Quaternion:
      if (single) return add_attribute(grid, index, c.name, quaternions_as<openvdb::math::Quats>(values));
      return add_attribute(grid, index, c.name, quaternions_as<openvdb::math::Quatd>(values));
    case Kind::Matrix:
      if (c.components.size() == 9) {
        if (single) return add_attribute(grid, index, c.name, matrices_as<openvdb::math::Mat3s>(values));
        return add_attribute(grid, index, c.name, matrices_as<openvdb::math::Mat3d>(values));
      }
      if (single) return add_attribute(grid, index, c.name, matrices_as<openvdb::math::Mat4s>(values));
      return add_attribute(grid, index, c.name, matrices_as<openvdb::math::Mat4d>(values));
    case Kind::Array:
      break;
  }
  const auto stride = static_cast<unsigned>(c.components.size());
  // OpenVDB has no unsigned integers: each widens to the next signed type, as scalars do.
  switch (c.type) {
    case io::ScalarType::Int8:
      return add_array(grid, index, c.name, stride, values_as<std::int8_t>(values));
    case io::ScalarType::UInt8:
    case io::ScalarType::Int16:
      return add_array(grid, index, c.name, stride, values_as<std::int16_t>(values));
    case io::ScalarType::UInt16:
    case io::ScalarType::Int32:
      return add_array(grid, index, c.name, stride, values_as<std::int32_t>(values));
    case io::ScalarType::UInt32:
      return add_array(grid, index, c.name, stride, values_as<std::int64_t>(values));
    case io::ScalarType::Float32:
      return add_array(grid, index, c.name, stride, values_as<float>(values));
    case io::ScalarType::Float64:
      break;
  }
  add_array(grid, index, c.name, stride, std::vector<double>(values.begin(), values.end()));
}

// The components of every point, point after point.
std::vector<double> interleaved(const io::PointFile& source, const std::vector<std::string>& names) {
  const std::size_t n = source.point_count(), k = names.size();
  std::vector<double> out(n * k);
  for (std::size_t c = 0; c < k; ++c) {
    const std::vector<double> column = source.read_scalar(names[c]);
    for (std::size_t i = 0; i < n; ++i) out[i * k + c] = column[i];
  }
  return out;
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
    grid =
        openvdb::points::createPointDataGrid<decltype(codec_type), PointDataGrid>(*index, position_wrapper, *transform);
  });
  grid->setName("points");
  for (const Compound& compound : plan.compounds) {
    add_compound(*grid, *index, compound, interleaved(source, compound.components));
  }
  for (const io::AttributeInfo& scalar : plan.scalars)
    add_scalar(*grid, *index, scalar, source.read_scalar(scalar.name));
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
