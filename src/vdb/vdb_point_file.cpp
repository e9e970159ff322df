#include "vdb/vdb_point_file.hpp"

#include <algorithm>
#include <new>
#include <set>
#include <sstream>
#include <stdexcept>

#include <openvdb/openvdb.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>
#include <tbb/parallel_for.h>

#include "io/index_range.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "vdb/content_uuid.hpp"
#include "vdb/file_grid_order.hpp"
#include "vdb/position_codes.hpp"
#include "vdb/rebucket.hpp"
#include "vdb/vdb_file_content.hpp"
#include "vdb/vdb_file_layout.hpp"
#include "vdb/vdb_grid_access.hpp"
#include "vdb/vdb_names.hpp"

namespace probedeform::vdb {

using openvdb::Index64;
using openvdb::points::PointDataGrid;
using openvdb::points::PointDataTree;

namespace {

openvdb::NamePair position_type(PositionCodec codec) {
  using namespace openvdb::points;
  switch (codec) {
    case PositionCodec::Null:
      return TypedAttributeArray<openvdb::Vec3f, NullCodec>::attributeType();
    case PositionCodec::Fixed16:
      return TypedAttributeArray<openvdb::Vec3f, FixedPointCodec<false>>::attributeType();
    case PositionCodec::Fixed8:
      return TypedAttributeArray<openvdb::Vec3f, FixedPointCodec<true>>::attributeType();
    case PositionCodec::Truncate:
      break;
  }
  return TypedAttributeArray<openvdb::Vec3f, TruncateCodec>::attributeType();
}

// "grid 'NAME': " for the first grid of `path` that cannot be read, or "" if all can.
std::string grid_that_fails(const std::string& path, const std::vector<std::string>& grids) {
  try {
    openvdb::io::File file(path);
    file.open(/*delayLoad=*/false);  // each readGrid reads its grid whole
    for (const std::string& grid : grids) {
      try {
        (void)file.readGrid(grid);
      } catch (const openvdb::Exception&) {
        return "grid '" + grid + "': ";
      }
    }
  } catch (const openvdb::Exception&) {
  }
  return "";
}

// Called in a catch block while OpenVDB reads `name`: its failure as an InputError naming
// the file. Its own exceptions and stream failures say what; an allocation it could not
// make was asked for by a size in the file (bloscFromStream allocates the compressed size
// the file states, unchecked), so the file is corrupt.
[[noreturn]] void rethrow_read_failure(const std::string& name) {
  try {
    throw;
  } catch (const InputError&) {
    throw;
  } catch (const openvdb::Exception& e) {
    throw InputError(name + ": not a readable OpenVDB file: " + e.what());
  } catch (const std::ios_base::failure& e) {
    throw InputError(name + ": not a readable OpenVDB file: " + e.what());
  } catch (const std::bad_alloc&) {
    throw InputError(name + ": not a readable OpenVDB file: a size in it asks for more memory than there is (corrupt)");
  } catch (const std::length_error&) {
    throw InputError(name + ": not a readable OpenVDB file: a size in it is beyond any container (corrupt)");
  }
}

}  // namespace

VdbPointFile::VdbPointFile(std::unique_ptr<Content> content) : content_(std::move(content)) {}
VdbPointFile::VdbPointFile(const VdbPointFile& other) : content_(other.content_->copy()) {}
VdbPointFile::~VdbPointFile() = default;

namespace {

// The layout of the regular file at `path`, read strictly up to the trees: truncation and
// corrupt sizes there are ours to find (OpenVDB read a header cut short as a file without
// grids). IoError for a missing or irregular file, InputError for a bad layout.
VdbFileLayout checked_layout(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw IoError(path.string() + ": cannot open: " +
                  (std::filesystem::exists(path, error) ? "not a regular file" : "No such file or directory"));
  }
  return read_vdb_file_layout(path);
}

}  // namespace

std::unique_ptr<VdbPointFile> VdbPointFile::load_compressed(const std::filesystem::path& path) {
  openvdb::initialize();  // the registry of grid and attribute types; idempotent
  const std::string name = path.string();
  const VdbFileLayout layout = checked_layout(path);
  auto content = std::make_unique<Content>();
  content->source = name;
  try {
    openvdb::io::File file(name);
    // Delayed loading copies a file below OPENVDB_DELAYED_LOAD_COPY_MAX_BYTES (500 MB) to a
    // temporary file first, lest it change before it is read: a second read and write of
    // the whole file (more than the read itself at 10M points). decompress() reads every
    // array right after; our writers replace a file by renaming, never in place.
    file.setCopyMaxBytes(0);
    file.open(/*delayLoad=*/true);  // the arrays are decompressed by decompress(), in parallel
    content->grids = in_order(std::move(*file.getGrids()), layout.names);
    content->metadata = file.getMetadata();
    file.close();
  } catch (const openvdb::LookupError& e) {
    if (std::string_view(e.what()).find("unregistered type") == std::string_view::npos) {
      throw InputError(name + ": not a readable OpenVDB file: " + e.what());
    }
    // A studio's own codec, or a newer OpenVDB's type. OpenVDB names only the type; find
    // the grid by reading them one by one.
    throw InputError(name + ": " + grid_that_fails(name, layout.names) + "a type that this OpenVDB (" +
                     openvdb::getLibraryVersionString() + ") does not know: " + e.what());
  } catch (...) {
    rethrow_read_failure(name);
  }
  if (!content->metadata) content->metadata = std::make_shared<openvdb::MetaMap>();
  try {
    content->index();  // counts the points, which can read a delayed array
  } catch (...) {
    rethrow_read_failure(name);
  }
  return std::unique_ptr<VdbPointFile>(new VdbPointFile(std::move(content)));
}

void VdbPointFile::check_header(const std::filesystem::path& path) {
  openvdb::initialize();
  const std::string name = path.string();
  (void)checked_layout(path);
  try {
    openvdb::io::File file(name);
    // The header and the grid descriptors, no grid. Not delayed: that would map the file
    // and first copy it whole to a temporary file.
    file.open(/*delayLoad=*/false);
    file.close();
  } catch (...) {
    rethrow_read_failure(name);
  }
}

std::unique_ptr<VdbPointFile> VdbPointFile::load(const std::filesystem::path& path) {
  auto file = load_compressed(path);
  file->decompress();
  return file;
}

void VdbPointFile::decompress() {
  // OpenVDB would read the arrays one by one as they are first used.
  try {
    for (const PointGridView& view : content_->points) {
      tbb::parallel_for(std::size_t{0}, view.leaves.size(), [&](std::size_t l) {
        const auto& set = view.leaves[l]->attributeSet();
        for (std::size_t a = 0; a < set.size(); ++a) set.getConst(a)->loadData();
      });
    }
  } catch (...) {
    rethrow_read_failure(content_->source);
  }
}

io::FileFormat VdbPointFile::format() const { return io::FileFormat::Vdb; }

std::size_t VdbPointFile::point_count() const { return content_->point_count; }

std::vector<io::AttributeInfo> VdbPointFile::attributes() const {
  // Positions first, and always: a grid without leaves (or a file of volumes only) has no
  // descriptor to say so, but zero points still have positions.
  std::vector<io::AttributeInfo> all;
  std::set<std::string> seen;
  for (const std::string& name : vector_component_names("P")) {
    all.push_back({name, io::ScalarType::Float32, false});
    seen.insert(name);
  }
  for (const PointGridView& view : content_->points) {
    for (const ScalarSlot& slot : scalar_slots(*view.grid)) {
      if (seen.insert(slot.name).second) all.push_back({slot.name, slot.type, false});
    }
  }
  return all;
}

namespace {

// The 3-vector attribute whose components `names` are, in order, if they are.
std::optional<std::string> vector_of(const std::array<std::string, 3>& names) {
  const auto first = as_vector_component(names[0]);
  if (!first || first->component != 0 || vector_component_names(first->vector) != names) return std::nullopt;
  return first->vector;
}

// Calls f(view, first, count, offset) for each point grid holding points of [begin, begin +
// count) of the file: its points first..first+count-1 are the range's offset..offset+count-1.
template <class Views, class F>
void for_each_grid_in(Views& views, std::uint64_t begin, std::uint64_t count, F&& f) {
  const std::uint64_t end = begin + count;
  for (auto& view : views) {
    const std::uint64_t low = std::max(begin, view.start), high = std::min(end, view.start + view.count);
    if (low < high) f(view, low - view.start, high - low, low - begin);
  }
}

}  // namespace

std::vector<double> VdbPointFile::read_scalar(std::string_view name) const {
  std::vector<double> out(point_count());
  read_scalar_range(name, 0, out);
  return out;
}

void VdbPointFile::write_scalar(std::string_view name, std::span<const double> values) {
  if (values.size() != point_count()) {
    throw std::invalid_argument("write_scalar: " + std::to_string(values.size()) + " values for " +
                                std::to_string(point_count()) + " points");
  }
  write_scalar_range(name, 0, values);
}

void VdbPointFile::read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const {
  io::check_index_range(begin, out.size(), point_count(), content_->source + ": points");
  if (!has_attribute(name)) throw InputError(content_->source + ": no attribute '" + std::string(name) + "'");
  for_each_grid_in(content_->points, begin, out.size(),
                   [&](const PointGridView& view, std::uint64_t first, std::uint64_t count, std::uint64_t offset) {
                     const auto part = out.subspan(offset, count);
                     if (const auto slot = find_slot(*view.grid, name)) {
                       gather_scalar(view, *slot, first, part);
                     } else {
                       std::fill(part.begin(), part.end(), 0.0);  // this grid lacks the attribute
                     }
                   });
}

void VdbPointFile::write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) {
  io::check_index_range(begin, values.size(), point_count(), content_->source + ": points");
  if (!has_attribute(name)) throw InputError(content_->source + ": no attribute '" + std::string(name) + "'");
  const auto component = as_vector_component(name);
  if (component && component->vector == "P") {
    // Positions move the points, so they are written whole.
    const auto names = vector_component_names("P");
    std::vector<double> xyz = read_vec3(names);
    for (std::size_t i = 0; i < values.size(); ++i) xyz[3 * (begin + i) + component->component] = values[i];
    return write_vec3(names, xyz);
  }
  for_each_grid_in(content_->points, begin, values.size(),
                   [&](PointGridView& view, std::uint64_t first, std::uint64_t count, std::uint64_t offset) {
                     if (const auto slot = find_slot(*view.grid, name))
                       scatter_scalar(view, *slot, first, values.subspan(offset, count));
                   });
}

std::vector<double> VdbPointFile::read_vec3(const std::array<std::string, 3>& names) const {
  std::vector<double> out(3 * point_count());
  read_vec3_range(names, 0, out);
  return out;
}

void VdbPointFile::write_vec3(const std::array<std::string, 3>& names, std::span<const double> xyz) {
  if (xyz.size() != 3 * point_count()) {
    throw std::invalid_argument("write_vec3: " + std::to_string(xyz.size()) + " values for " +
                                std::to_string(point_count()) + " points");
  }
  if (vector_of(names) == "P") return move_points(xyz);
  write_vec3_range(names, 0, xyz);
}

void VdbPointFile::read_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                                   std::span<double> xyz) const {
  const auto vector = vector_of(names);
  const bool stored_whole =
      vector && std::all_of(content_->points.begin(), content_->points.end(), [&](const auto& view) {
        return *vector == "P" || has_vec3_attribute(*view.grid, *vector) || !find_slot(*view.grid, names[0]);
      });
  if (!stored_whole) return PointFile::read_vec3_range(names, begin, xyz);  // strided, or not one attribute
  io::check_index_range(begin, xyz.size() / 3, point_count(), content_->source + ": points");
  if (!has_attribute(names[0])) throw InputError(content_->source + ": no attribute '" + names[0] + "'");
  for_each_grid_in(content_->points, begin, xyz.size() / 3,
                   [&](const PointGridView& view, std::uint64_t first, std::uint64_t count, std::uint64_t offset) {
                     const auto part = xyz.subspan(3 * offset, 3 * count);
                     if (*vector == "P") {
                       gather_positions(view, first, part);
                     } else if (has_vec3_attribute(*view.grid, *vector)) {
                       gather_vec3(view, *vector, first, part);
                     } else {
                       std::fill(part.begin(), part.end(), 0.0);
                     }
                   });
}

void VdbPointFile::write_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                                    std::span<const double> xyz) {
  const auto vector = vector_of(names);
  if (vector == "P") {
    std::vector<double> all = read_vec3(names);
    std::copy(xyz.begin(), xyz.end(), all.begin() + static_cast<std::ptrdiff_t>(3 * begin));
    return move_points(all, [&] { std::vector<double>().swap(all); });
  }
  const bool stored_whole =
      vector && std::all_of(content_->points.begin(), content_->points.end(), [&](const auto& view) {
        return has_vec3_attribute(*view.grid, *vector) || !find_slot(*view.grid, names[0]);
      });
  if (!stored_whole) return PointFile::write_vec3_range(names, begin, xyz);
  io::check_index_range(begin, xyz.size() / 3, point_count(), content_->source + ": points");
  if (!has_attribute(names[0])) throw InputError(content_->source + ": no attribute '" + names[0] + "'");
  for_each_grid_in(content_->points, begin, xyz.size() / 3,
                   [&](PointGridView& view, std::uint64_t first, std::uint64_t count, std::uint64_t offset) {
                     if (has_vec3_attribute(*view.grid, *vector))
                       scatter_vec3(view, *vector, first, xyz.subspan(3 * offset, 3 * count));
                   });
}

void VdbPointFile::move_points(std::span<const double> xyz, const std::function<void()>& release) {
  for (std::size_t g = 0; g < content_->points.size(); ++g) {
    PointGridView& view = content_->points[g];
    const bool last = g + 1 == content_->points.size();
    // A caller that hands the positions over (release) lets each grid reuse their memory.
    rebucket_points(view, xyz.subspan(3 * view.start, 3 * view.count), last ? release : std::function<void()>{},
                    /*overwrite_xyz=*/static_cast<bool>(release));
  }
  if (content_->points.empty() && release) release();
  content_->index();
}

void VdbPointFile::write_positions(HugePageVector<double>&& xyz) {
  if (xyz.size() != 3 * point_count()) {
    throw std::invalid_argument("write_positions: " + std::to_string(xyz.size()) + " values for " +
                                std::to_string(point_count()) + " points");
  }
  move_points(xyz, [&] { HugePageVector<double>().swap(xyz); });
}

namespace {

// `descriptor` with P of type `type`: the same attributes in the same order (P first, where
// OpenVDB's own files have it), groups and metadata (default values, strings).
openvdb::points::AttributeSet::Descriptor::Ptr with_position_type(
    const openvdb::points::AttributeSet::Descriptor& descriptor, const openvdb::NamePair& type) {
  using Descriptor = openvdb::points::AttributeSet::Descriptor;
  std::vector<std::string> names(descriptor.size());
  for (const auto& [name, position] : descriptor.map()) names[position] = name;
  Descriptor::Ptr out = Descriptor::create(type);
  for (std::size_t position = 0; position < names.size(); ++position) {
    if (names[position] != "P") out = out->duplicateAppend(names[position], descriptor.type(position));
  }
  for (const auto& [group, offset] : descriptor.groupMap()) out->setGroup(group, offset);
  for (auto it = descriptor.getMetadata().beginMeta(); it != descriptor.getMetadata().endMeta(); ++it) {
    out->getMetadata().insertMeta(it->first, *it->second);
  }
  return out;
}

}  // namespace

void VdbPointFile::set_position_codec(PositionCodec codec) {
  using openvdb::points::AttributeArray;
  const openvdb::NamePair type = position_type(codec);
  const auto code_max = fixed_point_max(type.second);
  for (PointGridView& view : content_->points) {
    if (view.leaves.empty()) continue;
    const auto& old_descriptor = view.leaves.front()->attributeSet().descriptor();
    const std::size_t position = old_descriptor.find("P");
    if (old_descriptor.type(position) == type) continue;
    if (position != 0) {
      throw UnsupportedError(content_->source + ": grid '" + view.grid->getName() +
                             "': the codec of P can only change where P is the first attribute");
    }
    // OpenVDB refuses to drop P, so each leaf's set takes a descriptor with the new type
    // and a new P array.
    const auto descriptor = with_position_type(old_descriptor, type);
    tbb::parallel_for(std::size_t{0}, view.leaves.size(), [&](std::size_t l) {
      auto& leaf = *view.leaves[l];
      auto set = leaf.stealAttributeSet();
      const openvdb::Index count = static_cast<openvdb::Index>(set->getConst(position)->size());
      AttributeArray::Ptr positions = AttributeArray::create(type, count);
      {
        openvdb::points::AttributeHandle<openvdb::Vec3f> from(*set->getConst(position));
        openvdb::points::AttributeWriteHandle<openvdb::Vec3f> to(*positions);
        for (openvdb::Index i = 0; i < count; ++i) {
          const openvdb::Vec3f offset = from.get(i);
          to.set(i, openvdb::Vec3f(offset_for_nearest_code(offset[0], code_max),
                                   offset_for_nearest_code(offset[1], code_max),
                                   offset_for_nearest_code(offset[2], code_max)));
        }
      }
      set->resetDescriptor(descriptor, /*allowMismatchingDescriptors=*/true);
      set->replace(position, positions);
      leaf.replaceAttributeSet(set.release(), /*allowMismatchingDescriptors=*/true);
    });
  }
}

namespace {

// OpenVDB's io::File opens its own std::ofstream and never checks it after writing, so a
// full disk gave a truncated file and no error. Archive's writer takes any seekable stream:
// this one gives it the AtomicFile's, whose errors are checked.
class StreamArchive : public openvdb::io::Archive {
 public:
  void write_to(std::ostream& stream, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& metadata) const {
    Archive::write(stream, grids, /*seekable=*/true, metadata);
  }
};

}  // namespace

void VdbPointFile::save(const std::filesystem::path& path) const {
  openvdb::initialize();  // the registry of grid and attribute types; idempotent
  AtomicFile file(path);
  const openvdb::GridCPtrVec grids(content_->grids.begin(), content_->grids.end());
  try {
    StreamArchive().write_to(file.stream(), grids, *content_->metadata);
  } catch (const openvdb::Exception& e) {
    file.flush();  // a refused write is the cause: it throws the system's reason
    throw EnvironmentError(path.string() + ": cannot write: " + e.what());
  }
  file.flush();
  stamp_content_uuid(file.descriptor(), path.string());
  file.commit();
}

std::vector<std::string> VdbPointFile::add_float_attribute(const std::string& name, std::size_t components) {
  for (const PointGridView& view : content_->points) {
    if (view.grid->constTree().cbeginLeaf() && view.grid->constTree().cbeginLeaf()->attributeSet().descriptor().find(
                                                   name) != openvdb::points::AttributeSet::INVALID_POS) {
      throw InputError("attribute '" + name + "' exists already");
    }
  }
  for (PointGridView& view : content_->points) {
    if (components == 3) {
      openvdb::points::appendAttribute<openvdb::Vec3f>(view.grid->tree(), name);
    } else {
      openvdb::points::appendAttribute<openvdb::math::Mat3s>(view.grid->tree(), name, openvdb::math::Mat3s::zero());
    }
  }
  if (components == 3) {
    const auto names = vector_component_names(name);
    return {names.begin(), names.end()};
  }
  return matrix_component_names(name, 3);
}

std::string VdbPointFile::describe() const {
  std::ostringstream out;
  const std::size_t grids = content_->grids.size(), points = content_->points.size();
  out << "vdb (OpenVDB " << openvdb::getLibraryVersionString() << "): " << grids
      << (grids == 1 ? " grid, " : " grids, ") << points << (points == 1 ? " point grid" : " point grids");
  return out.str();
}

std::vector<std::string> VdbPointFile::extra_content() const {
  std::vector<std::string> lines;
  for (const auto& grid : content_->grids) {
    if (openvdb::gridPtrCast<PointDataGrid>(grid)) continue;
    lines.push_back("grid '" + grid->getName() + "' (" + grid->type() + ", " +
                    std::to_string(grid->activeVoxelCount()) + " active voxels), kept as it is");
  }
  for (auto it = content_->metadata->beginMeta(); it != content_->metadata->endMeta(); ++it) {
    lines.push_back("file metadata '" + it->first + "' (" + it->second->typeName() + "): " + it->second->str());
  }
  return lines;
}

std::unique_ptr<io::PointFile> VdbPointFile::clone() const { return std::make_unique<VdbPointFile>(*this); }

std::vector<GridSummary> VdbPointFile::grids() const {
  std::vector<GridSummary> out;
  for (const auto& grid : content_->grids) out.push_back(summarise_grid(*grid));
  return out;
}

std::vector<std::string> VdbPointFile::unconvertible_attributes() const {
  std::vector<std::string> out;
  for (const PointGridView& view : content_->points) {
    for (const std::string& name : attributes_without_scalars(*view.grid)) {
      out.push_back(view.grid->getName() + "/" + name);
    }
  }
  return out;
}

}  // namespace probedeform::vdb
