#include "vdb/vdb_fixture.hpp"

#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/AttributeArrayString.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/points/PointGroup.h>
#include <openvdb/tools/PointIndexGrid.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace probedeform::testing {

namespace {

namespace vdb = openvdb;
namespace pts = openvdb::points;
using vdb::Index;
using vdb::Vec3d;
using vdb::Vec3f;
using vdb::Vec3i;

void initialize() { vdb::initialize(); }  // idempotent: OpenVDB guards it itself

bool starts_with(std::string_view text, std::string_view prefix) { return text.substr(0, prefix.size()) == prefix; }

// ---------------------------------------------------------------------------------------
// Seeded values without state: every value of the zoo is a pure function of (seed, what,
// point, element), so the writer keeps no tables and no two attributes share a stream.

std::uint64_t mix(std::uint64_t x) {  // splitmix64's finaliser
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t hash = 0xCBF29CE484222325ull;
  for (const char c : text) hash = (hash ^ static_cast<unsigned char>(c)) * 0x100000001B3ull;
  return hash;
}

class Draw {
 public:
  Draw(std::uint64_t seed, std::string_view what) : key_(mix(seed ^ fnv1a(what))) {}

  std::uint64_t bits(std::size_t point, unsigned element = 0) const {
    return mix(key_ ^ mix(point * kElementsPerPoint + element));
  }
  // Uniform in [lo, hi), with all 53 bits of a double.
  double uniform(std::size_t point, unsigned element, double lo, double hi) const {
    constexpr double kTwoToMinus53 = 0x1p-53;
    return lo + (hi - lo) * static_cast<double>(bits(point, element) >> 11) * kTwoToMinus53;
  }
  float uniformf(std::size_t point, unsigned element, double lo, double hi) const {
    return static_cast<float>(uniform(point, element, lo, hi));
  }
  template <class Int>
  Int integer(std::size_t point, unsigned element = 0) const {  // any value of Int
    return static_cast<Int>(bits(point, element));
  }

 private:
  static constexpr std::uint64_t kElementsPerPoint = 64;  // more than any value has
  std::uint64_t key_;
};

// A random permutation of 0..n-1 (Fisher-Yates on the stream "what").
std::vector<std::size_t> permutation(std::size_t n, std::uint64_t seed, std::string_view what) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  const Draw draw(seed, what);
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[draw.bits(i) % i]);
  return order;
}

// ---------------------------------------------------------------------------------------
// Reading values as Numbers, whatever their type.

template <class... T>
struct TypeList {};
// Every value type OpenVDB registers for point attributes, but the strings and groups.
using ValueTypes = TypeList<bool, std::int8_t, std::int16_t, std::int32_t, std::int64_t, float, double, Vec3f, Vec3d,
                            Vec3i, vdb::math::Quats, vdb::math::Quatd, vdb::math::Mat3s, vdb::math::Mat3d,
                            vdb::math::Mat4s, vdb::math::Mat4d>;

// Calls f(T{}) for the value type spelled `name` ("vec3s"); false if it is none of them.
template <class F, class... T>
bool visit_value_type(std::string_view name, F&& f, TypeList<T...>) {
  return ((name == vdb::typeNameAsString<T>() ? (f(T{}), true) : false) || ...);
}

template <class T>
void append_numbers(const T& value, std::vector<Number>& out) {
  if constexpr (std::is_floating_point_v<T>) {
    out.emplace_back(static_cast<double>(value));
  } else if constexpr (std::is_integral_v<T>) {
    out.emplace_back(static_cast<std::int64_t>(value));
  } else if constexpr (vdb::VecTraits<T>::IsVec) {
    for (int i = 0; i < vdb::VecTraits<T>::Size; ++i) append_numbers(value[i], out);
  } else if constexpr (vdb::QuatTraits<T>::IsQuat) {
    for (int i = 0; i < 4; ++i) append_numbers(value[i], out);
  } else {
    static_assert(vdb::MatTraits<T>::IsMat, "an attribute value type");
    constexpr int kElements = vdb::MatTraits<T>::Size * vdb::MatTraits<T>::Size;
    for (int i = 0; i < kElements; ++i) append_numbers(value.asPointer()[i], out);  // row by row
  }
}

// Reads point i's numbers (every stride index) of one array.
using NumberReader = std::function<void(Index, std::vector<Number>&)>;

NumberReader number_reader(const pts::AttributeArray& array, const std::string& name) {
  NumberReader reader;
  const bool known = visit_value_type(
      array.type().first,
      [&](auto zero) {
        using T = decltype(zero);
        auto handle = std::make_shared<pts::AttributeHandle<T>>(array);
        reader = [handle](Index i, std::vector<Number>& out) {
          for (Index k = 0; k < handle->stride(); ++k) append_numbers(handle->get(i, k), out);
        };
      },
      ValueTypes{});
  if (!known)
    throw std::runtime_error("vdb fixture: attribute '" + name + "' has a type it cannot read: " + array.type().first);
  return reader;
}

std::map<std::string, std::string> metadata_text(const vdb::MetaMap& metadata, std::string_view skipped_prefix) {
  std::map<std::string, std::string> text;
  for (auto it = metadata.beginMeta(); it != metadata.endMeta(); ++it) {
    if (!skipped_prefix.empty() && starts_with(it->first, skipped_prefix)) continue;
    text[it->first] = it->second->str();
  }
  return text;
}

// ---------------------------------------------------------------------------------------
// Extraction: what a grid holds, decoded. The writer's expectation and the reader's result
// come from the same function, applied to the grid in memory and to the grid read back.

constexpr double kInVoxelSlack = 1e-6;  // voxels: a float offset may round to 0.5 exactly
constexpr std::string_view kDefaultPrefix = "default:";
constexpr std::string_view kFileMetadataPrefix = "file_";  // written by io::File itself

std::int64_t id_of(const pts::AttributeArray* ids, Index i, std::size_t sequence) {
  if (ids == nullptr) return static_cast<std::int64_t>(sequence);
  if (ids->type().first == vdb::typeNameAsString<std::int64_t>()) {
    return pts::AttributeHandle<std::int64_t>(*ids).get(i);
  }
  return pts::AttributeHandle<std::int32_t>(*ids).get(i);
}

void extract_points(const pts::PointDataGrid& grid, GridContent& content) {
  const auto& tree = grid.constTree();
  auto first = tree.cbeginLeaf();
  if (!first) return;
  const auto& descriptor = first->attributeSet().descriptor();

  content.attribute_order.resize(descriptor.size());
  for (const auto& [name, pos] : descriptor.map()) {
    content.attribute_order[pos] = name;
    const auto& array = first->constAttributeArray(pos);
    content.attributes[name] = AttributeLayout{descriptor.type(pos).first, descriptor.type(pos).second, array.stride(),
                                               array.isHidden(),           array.isTransient(),         0};
  }
  for (const auto& [key, text] : metadata_text(descriptor.getMetadata(), {})) {
    if (starts_with(key, kDefaultPrefix)) content.defaults[key.substr(kDefaultPrefix.size())] = text;
  }
  for (const auto& entry : descriptor.groupMap()) content.groups.push_back(entry.first);

  const vdb::math::Transform& transform = grid.transform();
  const std::size_t id_pos = descriptor.find("id");
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    const auto& set = leaf->attributeSet();
    for (const auto& [name, pos] : descriptor.map()) {
      if (leaf->constAttributeArray(pos).isUniform()) ++content.attributes[name].uniform_leaves;
    }
    const pts::AttributeHandle<Vec3f> positions(leaf->constAttributeArray("P"));
    const pts::AttributeArray* ids = id_pos == pts::AttributeSet::INVALID_POS ? nullptr : set.getConst(id_pos);

    std::vector<std::pair<std::string, NumberReader>> numbers;
    std::vector<std::pair<std::string, std::shared_ptr<pts::StringAttributeHandle>>> strings;
    for (const auto& [name, pos] : descriptor.map()) {
      const auto& array = leaf->constAttributeArray(pos);
      if (name == "P" || pts::isGroup(array)) continue;
      if (pts::isString(array)) {
        strings.emplace_back(name, std::make_shared<pts::StringAttributeHandle>(array, descriptor.getMetadata()));
      } else {
        numbers.emplace_back(name, number_reader(array, name));
      }
    }
    std::vector<std::pair<std::string, pts::GroupHandle>> groups;
    for (const std::string& group : content.groups) groups.emplace_back(group, leaf->groupHandle(group));

    for (auto it = leaf->beginIndexAll(); it; ++it) {
      const Index i = *it;
      PointContent point;
      const Vec3f offset = positions.get(i);
      const vdb::Coord ijk = it.getCoord();
      const Vec3d world = transform.indexToWorld(Vec3d(offset) + ijk.asVec3d());
      point.in_own_voxel = true;
      for (int a = 0; a < 3; ++a) {
        point.world[a] = world[a];
        point.voxel[a] = ijk[a];
        point.offset[a] = offset[a];
        point.in_own_voxel = point.in_own_voxel && std::abs(offset[a]) <= 0.5 + kInVoxelSlack;
      }
      for (const auto& [name, read] : numbers) read(i, point.values[name]);
      for (const auto& [name, handle] : strings) point.strings[name] = handle->get(i);
      for (const auto& [name, handle] : groups) {
        if (handle.get(i)) point.groups.insert(name);
      }
      const std::int64_t key = id_of(ids, i, content.order.size());
      if (!content.points.emplace(key, std::move(point)).second) {
        throw std::runtime_error("vdb fixture: grid '" + content.name + "' has id " + std::to_string(key) + " twice");
      }
      content.order.push_back(key);
    }
  }
}

GridContent extract(const vdb::GridBase& grid) {
  GridContent content;
  content.name = grid.getName();
  content.type = grid.type();
  const vdb::math::Mat4d matrix = grid.transform().baseMap()->getAffineMap()->getMat4();
  std::copy(matrix.asPointer(), matrix.asPointer() + 16, content.index_to_world.begin());
  const Vec3d voxel = grid.voxelSize();
  content.voxel_size = {voxel[0], voxel[1], voxel[2]};
  content.metadata = metadata_text(grid, kFileMetadataPrefix);
  content.leaf_count = grid.baseTree().leafCount();
  content.active_voxels = grid.activeVoxelCount();
  if (const auto* points = dynamic_cast<const pts::PointDataGrid*>(&grid)) {
    content.is_points = true;
    extract_points(*points, content);
  } else if (const auto* volume = dynamic_cast<const vdb::FloatGrid*>(&grid)) {
    content.background = volume->background();
    for (auto it = volume->cbeginValueOn(); it; ++it) {
      const vdb::Coord ijk = it.getCoord();
      content.voxels[{ijk[0], ijk[1], ijk[2]}] = *it;
    }
  }
  return content;
}

VdbContent extract_all(const vdb::GridCPtrVec& grids, const vdb::MetaMap& file_metadata) {
  VdbContent content;
  content.metadata = metadata_text(file_metadata, {});
  for (const auto& grid : grids) content.grids.push_back(extract(*grid));
  return content;
}

// ---------------------------------------------------------------------------------------
// Writing.

using SourceOfId = std::map<std::int64_t, std::size_t>;

// The index, in the arrays the grid was made from, of each point of `leaf` (through its id:
// bucketing reorders the points).
std::vector<std::size_t> sources_in(const pts::PointDataTree::LeafNodeType& leaf, const SourceOfId& source_of) {
  const pts::AttributeHandle<std::int32_t> ids(leaf.constAttributeArray("id"));
  std::vector<std::size_t> sources(ids.size());
  for (Index i = 0; i < ids.size(); ++i) sources[i] = source_of.at(ids.get(i));
  return sources;
}

// Appends attribute `name`, T stored with Codec, `stride` values per point, and sets every
// point's k-th value to value_of(source, k).
template <class T, class Codec = pts::NullCodec, class ValueOf>
void add_attribute(pts::PointDataTree& tree, const SourceOfId& source_of, const std::string& name, Index stride,
                   ValueOf value_of, const vdb::TypedMetadata<T>* default_value = nullptr) {
  const T uniform = default_value != nullptr ? default_value->value() : vdb::zeroVal<T>();
  pts::appendAttribute<T, Codec>(tree, name, uniform, stride, /*constantStride=*/true, default_value);
  for (auto leaf = tree.beginLeaf(); leaf; ++leaf) {
    const std::vector<std::size_t> sources = sources_in(*leaf, source_of);
    pts::AttributeWriteHandle<T> handle(leaf->attributeArray(name));
    for (Index i = 0; i < sources.size(); ++i) {
      for (Index k = 0; k < stride; ++k) handle.set(i, k, value_of(sources[i], k));
    }
  }
}

void add_string_attribute(pts::PointDataTree& tree, const SourceOfId& source_of, const std::string& name,
                          std::span<const std::string_view> values, const Draw& draw) {
  pts::appendAttribute<vdb::Name>(tree, name);
  // The strings live in the descriptor's metadata, shared by every leaf: insert them first
  // ("" is implicit: index 0).
  vdb::MetaMap& strings = tree.beginLeaf()->attributeSet().descriptorPtr()->getMetadata();
  pts::StringMetaInserter inserter(strings);
  for (const std::string_view value : values) {
    if (!value.empty()) inserter.insert(std::string(value));
  }
  for (auto leaf = tree.beginLeaf(); leaf; ++leaf) {
    const std::vector<std::size_t> sources = sources_in(*leaf, source_of);
    pts::StringAttributeWriteHandle handle(leaf->attributeArray(name), strings);
    for (Index i = 0; i < sources.size(); ++i) {
      handle.set(i, std::string(values[draw.bits(sources[i]) % values.size()]));
    }
  }
}

// Appends group `name` with each point a member with probability `fraction`.
void add_group(pts::PointDataTree& tree, const SourceOfId& source_of, const std::string& name, double fraction,
               std::uint64_t seed) {
  pts::appendGroup(tree, name);
  const Draw draw(seed, "group " + name);
  for (auto leaf = tree.beginLeaf(); leaf; ++leaf) {
    const std::vector<std::size_t> sources = sources_in(*leaf, source_of);
    pts::GroupWriteHandle handle = leaf->groupWriteHandle(name);
    for (Index i = 0; i < sources.size(); ++i) handle.set(i, draw.uniform(sources[i], 0, 0, 1) < fraction);
  }
}

// Calls f(Codec{}) for P's codec spelled `name`.
template <class F>
void visit_position_codec(std::string_view name, F&& f) {
  if (name == "null") return f(pts::NullCodec{});
  if (name == "fxpt16") return f(pts::FixedPointCodec<false>{});
  if (name == "fxpt8") return f(pts::FixedPointCodec<true>{});
  if (name == "trnc") return f(pts::TruncateCodec{});
  throw std::invalid_argument("vdb fixture: unknown position codec '" + std::string(name) + "'");
}

// A point grid with P (from `world`, in `codec`) and int32 `id` (ids[source]), and the map
// from id to source index that the other attributes are filled through.
struct NewPointGrid {
  pts::PointDataGrid::Ptr grid;
  SourceOfId source_of;
};

NewPointGrid make_point_grid(const std::string& name, const std::vector<Vec3d>& world,
                             const std::vector<std::int32_t>& ids, std::string_view codec,
                             vdb::math::Transform::Ptr transform) {
  const pts::PointAttributeVector<Vec3d> positions(world);
  const auto index = vdb::tools::createPointIndexGrid<vdb::tools::PointIndexGrid>(positions, *transform);
  NewPointGrid made;
  visit_position_codec(codec, [&](auto codec_tag) {
    made.grid = pts::createPointDataGrid<decltype(codec_tag), pts::PointDataGrid>(*index, positions, *transform);
  });
  made.grid->setName(name);
  pts::appendAttribute<std::int32_t>(made.grid->tree(), "id");
  pts::populateAttribute(made.grid->tree(), index->tree(), "id", pts::PointAttributeVector<std::int32_t>(ids));
  for (std::size_t s = 0; s < ids.size(); ++s) made.source_of[ids[s]] = s;
  return made;
}

// Points in a box of half-size `half` around `centre`.
std::vector<Vec3d> box_points(std::size_t n, const Vec3d& centre, double half, const Draw& draw) {
  std::vector<Vec3d> points(n);
  for (std::size_t s = 0; s < n; ++s) {
    for (unsigned a = 0; a < 3; ++a) points[s][a] = centre[a] + draw.uniform(s, a, -half, half);
  }
  return points;
}

Vec3f unit_vector(const Draw& draw, std::size_t s) {
  const Vec3f v(draw.uniformf(s, 0, -1, 1), draw.uniformf(s, 1, -1, 1), draw.uniformf(s, 2, -1, 1));
  constexpr float kTooShort = 0.05f;  // a direction too close to zero to normalise well
  return v.length() < kTooShort ? Vec3f(0, 0, 1) : v.unit();
}

// The zoo's "points" grid: half the points in a box around the origin, half in a box far
// from it, so that world positions need more digits than the voxel offsets.
constexpr double kNearHalfSize = 1.2;
const Vec3d kFarCentre(37.3, -12.9, 5.1);
constexpr double kFarHalfSize = 1.6;
constexpr float kUniformDensity = 0.25f;
constexpr float kPscaleDefault = 0.05f;
constexpr std::array<std::string_view, 4> kZooNames = {"", "rock", "tree trunk", "water"};

pts::PointDataGrid::Ptr make_zoo_points(const ZooOptions& options, Zoo& zoo) {
  const std::size_t n = options.point_count;
  const Draw where(options.seed, "P");
  std::vector<Vec3d> world(n);
  const auto near_points = box_points(n, Vec3d(0.0), kNearHalfSize, where);
  const auto far_points = box_points(n, kFarCentre, kFarHalfSize, where);
  for (std::size_t s = 0; s < n; ++s) world[s] = s % 2 == 0 ? near_points[s] : far_points[s];

  const std::vector<std::size_t> shuffled = permutation(n, options.seed, "id");
  std::vector<std::int32_t> ids(n);
  for (std::size_t s = 0; s < n; ++s) {
    ids[s] = static_cast<std::int32_t>(shuffled[s]);
    zoo.requested[ids[s]] = {world[s][0], world[s][1], world[s][2]};
  }

  NewPointGrid made = make_point_grid("points", world, ids, options.position_codec,
                                      vdb::math::Transform::createLinearTransform(options.voxel_size));
  auto& tree = made.grid->tree();
  const SourceOfId& source_of = made.source_of;
  const std::uint64_t seed = options.seed;
  auto draw = [seed](std::string_view what) { return Draw(seed, what); };

  add_attribute<Vec3f>(tree, source_of, "v", 1, [d = draw("v")](std::size_t s, Index) {
    return Vec3f(d.uniformf(s, 0, -3, 3), d.uniformf(s, 1, -3, 3), d.uniformf(s, 2, -3, 3));
  });
  add_attribute<Vec3f, pts::UnitVecCodec>(tree, source_of, "N", 1,
                                          [d = draw("N")](std::size_t s, Index) { return unit_vector(d, s); });
  add_attribute<Vec3f, pts::FixedPointCodec<false, pts::UnitRange>>(
      tree, source_of, "Cd", 1, [d = draw("Cd")](std::size_t s, Index) {
        return Vec3f(d.uniformf(s, 0, 0, 1), d.uniformf(s, 1, 0, 1), d.uniformf(s, 2, 0, 1));
      });
  const vdb::TypedMetadata<float> pscale_default(kPscaleDefault);
  add_attribute<float, pts::TruncateCodec>(
      tree, source_of, "pscale", 1, [d = draw("pscale")](std::size_t s, Index) { return d.uniformf(s, 0, 0.01, 0.2); },
      &pscale_default);
  pts::appendAttribute<float>(tree, "density", kUniformDensity);  // collapsed: one value per leaf
  add_attribute<double>(tree, source_of, "mass", 1,
                        [d = draw("mass")](std::size_t s, Index) { return d.uniform(s, 0, 0.5, 2.0); });
  add_attribute<std::int8_t>(tree, source_of, "i8", 1,
                             [d = draw("i8")](std::size_t s, Index) { return d.integer<std::int8_t>(s); });
  add_attribute<std::int16_t>(tree, source_of, "i16", 1,
                              [d = draw("i16")](std::size_t s, Index) { return d.integer<std::int16_t>(s); });
  // Beyond 2^53, so that a round trip through double would show.
  add_attribute<std::int64_t>(tree, source_of, "big", 1,
                              [d = draw("big")](std::size_t s, Index) { return d.integer<std::int64_t>(s); });
  add_attribute<bool>(tree, source_of, "alive", 1,
                      [d = draw("alive")](std::size_t s, Index) { return d.bits(s) % 2 == 1; });
  add_attribute<Vec3d>(tree, source_of, "vd", 1, [d = draw("vd")](std::size_t s, Index) {
    return Vec3d(d.uniform(s, 0, -1e3, 1e3), d.uniform(s, 1, -1e3, 1e3), d.uniform(s, 2, -1e3, 1e3));
  });
  add_attribute<Vec3i>(tree, source_of, "vi", 1, [d = draw("vi")](std::size_t s, Index) {
    return Vec3i(d.integer<std::int32_t>(s, 0), d.integer<std::int32_t>(s, 1), d.integer<std::int32_t>(s, 2));
  });
  add_attribute<vdb::math::Quats>(tree, source_of, "orient", 1, [d = draw("orient")](std::size_t s, Index) {
    vdb::math::Quats q(d.uniformf(s, 0, -1, 1), d.uniformf(s, 1, -1, 1), d.uniformf(s, 2, -1, 1),
                       d.uniformf(s, 3, 0.1, 1));
    return q.unit();
  });
  add_attribute<vdb::math::Mat4s>(tree, source_of, "xform", 1, [d = draw("xform")](std::size_t s, Index) {
    vdb::math::Mat4s m;
    for (unsigned e = 0; e < 16; ++e) m.asPointer()[e] = d.uniformf(s, e, -2, 2);
    return m;
  });
  add_attribute<float>(tree, source_of, "weights3", 3,
                       [d = draw("weights3")](std::size_t s, Index k) { return d.uniformf(s, k, 0, 1); });
  add_string_attribute(tree, source_of, "name", kZooNames, draw("name"));
  // Nine groups need two group arrays (eight bits each); each a different share of points.
  for (std::size_t g = 0; g < kZooGroups.size(); ++g) {
    add_group(tree, source_of, std::string(kZooGroups[g]), 0.1 * static_cast<double>(g + 1), seed);
  }
  made.grid->insertMeta("creator", vdb::StringMetadata("probedeform vdb fixture"));
  made.grid->insertMeta("fps", vdb::FloatMetadata(24.0f));
  return made.grid;
}

// The second point grid: other voxel size, a translated transform, P exact.
const Vec3d kMoreCentre(-20.4, 3.3, 8.8);
constexpr double kMoreHalfSize = 2.5;
const Vec3d kMoreTranslation(0.05, 0.1, -0.07);
constexpr double kHotFraction = 0.3;

pts::PointDataGrid::Ptr make_more_points(const ZooOptions& options, Zoo& zoo) {
  const std::vector<Vec3d> world = box_points(kMoreCount, kMoreCentre, kMoreHalfSize, Draw(options.seed, "more P"));
  const std::vector<std::size_t> shuffled = permutation(kMoreCount, options.seed, "more id");
  std::vector<std::int32_t> ids(kMoreCount);
  for (std::size_t s = 0; s < kMoreCount; ++s) {
    ids[s] = static_cast<std::int32_t>(kMoreFirstId + static_cast<std::int64_t>(shuffled[s]));
    zoo.requested[ids[s]] = {world[s][0], world[s][1], world[s][2]};
  }
  auto transform = vdb::math::Transform::createLinearTransform(kMoreVoxelSize);
  transform->postTranslate(kMoreTranslation);
  NewPointGrid made = make_point_grid("more", world, ids, "null", transform);
  auto& tree = made.grid->tree();
  add_attribute<Vec3f>(tree, made.source_of, "v", 1, [d = Draw(options.seed, "more v")](std::size_t s, Index) {
    return Vec3f(d.uniformf(s, 0, -1, 1), d.uniformf(s, 1, -1, 1), d.uniformf(s, 2, -1, 1));
  });
  add_attribute<float>(
      tree, made.source_of, "temperature", 1,
      [d = Draw(options.seed, "temperature")](std::size_t s, Index) { return d.uniformf(s, 0, 250, 400); });
  add_group(tree, made.source_of, "hot", kHotFraction, options.seed);
  return made.grid;
}

vdb::FloatGrid::Ptr make_volume() {
  auto volume = vdb::FloatGrid::create(/*background=*/0.0f);
  volume->setName("density_volume");
  volume->setGridClass(vdb::GRID_FOG_VOLUME);
  auto transform = vdb::math::Transform::createLinearTransform(0.5);
  transform->postTranslate(Vec3d(0.125, -0.25, 0.5));
  volume->setTransform(transform);
  auto accessor = volume->getAccessor();
  for (int i = 0; i < static_cast<int>(kVolumeVoxels); ++i) {
    accessor.setValue(vdb::Coord(3 * i, -i, 2 * i - 4), 0.5f + static_cast<float>(i));
  }
  volume->insertMeta("units", vdb::StringMetadata("kg/m^3"));
  return volume;
}

vdb::MetaMap zoo_file_metadata() {
  vdb::MetaMap metadata;
  metadata.insertMeta("project", vdb::StringMetadata("probedeform codec zoo"));
  metadata.insertMeta("frame", vdb::Int32Metadata(42));
  return metadata;
}

void write_file(const std::filesystem::path& path, const vdb::GridCPtrVec& grids, const vdb::MetaMap& metadata) {
  vdb::io::File file(path.string());
  file.write(grids, metadata);
  file.close();
}

// A codec that only this fixture knows, like a studio's own: floats stored as they are,
// under a name no OpenVDB registers.
struct StudioCodec {
  template <typename T>
  struct Storage {
    using Type = T;
  };
  template <typename T>
  static void decode(const T& stored, T& value) {
    value = stored;
  }
  template <typename T>
  static void encode(const T& value, T& stored) {
    stored = value;
  }
  static const char* name() { return "studio_log"; }
};
using StudioArray = pts::TypedAttributeArray<float, StudioCodec>;

// Registered for its lifetime only, exceptions included.
struct ScopedRegistration {
  ScopedRegistration() { StudioArray::registerType(); }
  ~ScopedRegistration() { StudioArray::unregisterType(); }
  ScopedRegistration(const ScopedRegistration&) = delete;
  ScopedRegistration& operator=(const ScopedRegistration&) = delete;
};

// ---------------------------------------------------------------------------------------
// Differences.

class Report {
 public:
  template <class... Parts>
  void add(const Parts&... parts) {
    if (lines_.size() == kMaxDifferences) {
      ++left_out_;
      return;
    }
    std::ostringstream line;
    line << std::setprecision(17);
    (line << ... << parts);
    lines_.push_back(line.str());
  }
  std::vector<std::string> finish() {
    if (left_out_ > 0) lines_.push_back("... and " + std::to_string(left_out_) + " more differences");
    return std::move(lines_);
  }

 private:
  std::vector<std::string> lines_;
  std::size_t left_out_ = 0;
};

std::string text(const std::vector<Number>& numbers) {
  std::ostringstream out;
  out << std::setprecision(17) << "(";
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    out << (i ? " " : "");
    std::visit([&](auto value) { out << value; }, numbers[i]);
  }
  return out.str() + ")";
}

template <class T>
std::string text(const T& value) {
  std::ostringstream out;
  out << std::setprecision(17) << value;
  return out.str();
}
template <class Names>
std::string joined(const Names& names) {
  std::string out = "{";
  for (const auto& name : names) out += (out.size() > 1 ? " " : "") + name;
  return out + "}";
}
std::string text(const std::set<std::string>& names) { return joined(names); }
std::string text(const std::vector<std::string>& names) { return joined(names); }
template <class T, std::size_t N>
std::string text(const std::array<T, N>& values) {
  std::ostringstream out;
  out << std::setprecision(17) << "(";
  for (std::size_t i = 0; i < N; ++i) out << (i ? " " : "") << values[i];
  return out.str() + ")";
}

// Bit for bit: -0.0 differs from 0.0.
bool same(const Number& a, const Number& b) {
  if (a.index() != b.index()) return false;
  if (const auto* x = std::get_if<double>(&a))
    return std::bit_cast<std::uint64_t>(*x) == std::bit_cast<std::uint64_t>(std::get<double>(b));
  return std::get<std::int64_t>(a) == std::get<std::int64_t>(b);
}
bool same(const std::vector<Number>& a, const std::vector<Number>& b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](const Number& x, const Number& y) { return same(x, y); });
}

// Reports keys missing from or added to `actual`, and values that differ (by `equal`).
template <class Map, class Equal>
void compare_maps(Report& report, const std::string& what, const Map& expected, const Map& actual, Equal equal) {
  for (const auto& [key, value] : expected) {
    const auto found = actual.find(key);
    if (found == actual.end()) {
      report.add(what, " '", text(key), "': missing");
    } else if (!equal(value, found->second)) {
      report.add(what, " '", text(key), "': expected ", text(value), ", got ", text(found->second));
    }
  }
  for (const auto& entry : actual) {
    if (!expected.count(entry.first)) report.add(what, " '", text(entry.first), "': not expected");
  }
}
template <class Map>
void compare_maps(Report& report, const std::string& what, const Map& expected, const Map& actual) {
  compare_maps(report, what, expected, actual, std::equal_to<>());
}

template <class T>
void compare_value(Report& report, const std::string& what, const T& expected, const T& actual) {
  if (!(expected == actual)) report.add(what, ": expected ", text(expected), ", got ", text(actual));
}

// The largest error a stored position may have, in world units per axis.
std::array<double, 3> position_tolerance(const GridContent& actual, const Allowance& allowance) {
  constexpr double kOffsetRounding = 0x1p-23;  // voxels: a double offset rounded to float (2^-25), with room
  const auto p = actual.attributes.find("P");
  const double quantum = p == actual.attributes.end() ? 0.0 : position_quantum(p->second.codec);
  std::array<double, 3> tolerance{};
  for (int a = 0; a < 3; ++a) {
    tolerance[a] = (allowance.position_quanta * quantum + kOffsetRounding) * actual.voxel_size[a];
  }
  return tolerance;
}

void compare_point(Report& report, const std::string& where, const PointContent& expected, const PointContent& actual,
                   const std::array<double, 3>& tolerance, const Allowance& allowance) {
  if (allowance.position_quanta == 0.0) {
    compare_value(report, where + " world position", expected.world, actual.world);
    compare_value(report, where + " voxel", expected.voxel, actual.voxel);
  } else {
    for (int a = 0; a < 3; ++a) {
      const double error = std::abs(actual.world[a] - expected.world[a]);
      if (!(error <= tolerance[a])) {
        report.add(where, " world[", a, "]: expected ", expected.world[a], ", got ", actual.world[a], " (error ", error,
                   " > ", tolerance[a], ")");
      }
    }
  }
  if (!actual.in_own_voxel) {
    report.add(where, ": outside its voxel, offset ", text(actual.offset));
  }
  compare_maps(report, where + " attribute", expected.values, actual.values,
               [](const std::vector<Number>& a, const std::vector<Number>& b) { return same(a, b); });
  compare_maps(report, where + " string", expected.strings, actual.strings);
  compare_value(report, where + " groups", expected.groups, actual.groups);
}

void compare_grid(Report& report, const GridContent& expected, const GridContent& actual, const Allowance& allowance) {
  const std::string grid = "grid '" + expected.name + "'";
  compare_value(report, grid + " type", expected.type, actual.type);
  compare_value(report, grid + " transform", expected.index_to_world, actual.index_to_world);
  compare_maps(report, grid + " metadata", expected.metadata, actual.metadata);
  if (!expected.is_points) {
    compare_value(report, grid + " active voxels", expected.active_voxels, actual.active_voxels);
    compare_value(report, grid + " background", expected.background, actual.background);
    compare_maps(report, grid + " voxel", expected.voxels, actual.voxels);
    return;
  }
  if (!allowance.rebucketed) {
    compare_value(report, grid + " leaf count", expected.leaf_count, actual.leaf_count);
    compare_value(report, grid + " active voxels", expected.active_voxels, actual.active_voxels);
  }
  compare_maps(report, grid + " attribute", expected.attributes, actual.attributes,
               [&](AttributeLayout a, AttributeLayout b) {
                 if (allowance.rebucketed) a.uniform_leaves = b.uniform_leaves;
                 return a == b;
               });
  compare_maps(report, grid + " default value of", expected.defaults, actual.defaults);
  compare_value(report, grid + " groups", expected.groups, actual.groups);
  compare_value(report, grid + " point count", expected.points.size(), actual.points.size());

  const std::array<double, 3> tolerance = position_tolerance(actual, allowance);
  for (const auto& [id, point] : expected.points) {
    const auto found = actual.points.find(id);
    const std::string where = grid + " point id " + std::to_string(id);
    if (found == actual.points.end()) {
      report.add(where, ": missing");
    } else {
      compare_point(report, where, point, found->second, tolerance, allowance);
    }
  }
  for (const auto& entry : actual.points) {
    if (!expected.points.count(entry.first)) report.add(grid, " point id ", entry.first, ": not expected");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------

double as_double(const Number& number) {
  return std::visit([](auto value) { return static_cast<double>(value); }, number);
}

std::ostream& operator<<(std::ostream& out, const AttributeLayout& layout) {
  return out << "(" << layout.type << ", " << layout.codec << ", stride " << layout.stride
             << (layout.hidden ? ", hidden" : "") << (layout.transient ? ", transient" : "") << ", uniform in "
             << layout.uniform_leaves << " leaves)";
}

const GridContent& VdbContent::grid(std::string_view name) const {
  for (const GridContent& g : grids) {
    if (g.name == name) return g;
  }
  throw std::out_of_range("vdb fixture: no grid '" + std::string(name) + "'");
}
GridContent& VdbContent::grid(std::string_view name) {
  return const_cast<GridContent&>(std::as_const(*this).grid(name));
}

VdbContent read_vdb_points(const std::filesystem::path& path) {
  initialize();
  // io::Stream, not io::File: File::getGrids() returns the grids sorted by name, a stream
  // reads them in file order.
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("vdb fixture: cannot open " + path.string());
  vdb::io::Stream stream(in, /*delayLoad=*/false);
  const vdb::GridPtrVecPtr grids = stream.getGrids();
  return extract_all(vdb::GridCPtrVec(grids->begin(), grids->end()), *stream.getMetadata());
}

double position_quantum(std::string_view codec) {
  if (codec == "null") return 0x1p-24;  // a float's ulp at 0.5
  if (codec == "fxpt16") return 1.0 / 65535.0;
  if (codec == "fxpt8") return 1.0 / 255.0;
  if (codec == "trnc") return 0x1p-12;  // a half's ulp below 0.5 (10 fraction bits)
  throw std::invalid_argument("vdb fixture: unknown position codec '" + std::string(codec) + "'");
}

std::vector<std::string> differences(const VdbContent& expected, const VdbContent& actual, const Allowance& allowance) {
  Report report;
  compare_maps(report, "file metadata", expected.metadata, actual.metadata);
  std::vector<std::string> expected_names, actual_names;
  for (const auto& g : expected.grids) expected_names.push_back(g.name);
  for (const auto& g : actual.grids) actual_names.push_back(g.name);
  if (expected_names != actual_names) {
    report.add("grids: expected ", text(expected_names), " in file order, got ", text(actual_names));
  }
  for (const GridContent& grid : expected.grids) {
    const auto found = std::find_if(actual.grids.begin(), actual.grids.end(),
                                    [&](const GridContent& g) { return g.name == grid.name; });
    if (found != actual.grids.end()) compare_grid(report, grid, *found, allowance);
  }
  return report.finish();
}

Zoo write_codec_zoo(const std::filesystem::path& path, const ZooOptions& options) {
  initialize();
  Zoo zoo;
  vdb::GridCPtrVec grids{make_zoo_points(options, zoo)};
  if (options.second_grid) grids.push_back(make_more_points(options, zoo));
  if (options.volume) grids.push_back(make_volume());
  const vdb::MetaMap metadata = zoo_file_metadata();
  write_file(path, grids, metadata);
  zoo.content = extract_all(grids, metadata);
  return zoo;
}

UnregisteredAttribute write_unregistered_attribute_file(const std::filesystem::path& path) {
  initialize();
  const UnregisteredAttribute made{"studio_points", "wetness", "float", StudioCodec::name()};
  constexpr std::size_t kCount = 100;
  std::vector<std::int32_t> ids(kCount);
  std::iota(ids.begin(), ids.end(), 0);
  const ScopedRegistration registration;
  NewPointGrid grid = make_point_grid(made.grid, box_points(kCount, Vec3d(1.0), 1.0, Draw(1, "studio P")), ids,
                                      "fxpt16", vdb::math::Transform::createLinearTransform(0.1));
  add_attribute<float, StudioCodec>(grid.grid->tree(), grid.source_of, made.attribute, 1,
                                    [](std::size_t s, Index) { return static_cast<float>(s); });
  write_file(path, {grid.grid}, vdb::MetaMap());
  return made;
}

double computed_voxel_size(std::span<const double> xyz, unsigned points_per_voxel) {
  initialize();
  std::vector<Vec3d> positions(xyz.size() / 3);
  for (std::size_t i = 0; i < positions.size(); ++i) positions[i] = Vec3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return pts::computeVoxelSize(pts::PointAttributeVector<Vec3d>(positions), points_per_voxel);
}

}  // namespace probedeform::testing
