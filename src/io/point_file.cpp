#include "io/point_file.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "io/index_range.hpp"
#include "io/obj.hpp"
#include "io/off.hpp"
#include "io/ply.hpp"
#include "io/xyz.hpp"
#include "util/error.hpp"

namespace probedeform::io {

bool PointFile::has_attribute(std::string_view name) const {
  const auto all = attributes();
  return std::any_of(all.begin(), all.end(), [&](const auto& info) { return info.name == name; });
}

std::unique_ptr<PointFile> load_point_file(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".ply") return std::make_unique<PlyFile>(PlyFile::load(path));
  if (extension == ".xyz") return std::make_unique<XyzFile>(XyzFile::load(path));
  if (extension == ".obj") return std::make_unique<ObjFile>(ObjFile::load(path));
  if (extension == ".off") return std::make_unique<OffFile>(OffFile::load(path));
  // Read by src/vdb (pipeline/point_files.hpp opens it), which this folder does not include.
  if (extension == ".vdb") {
    throw UnsupportedError(path.string() + ": .vdb files are read by the vdb library, not here");
  }
  if (extension.empty()) {
    throw InputError(path.string() + ": no file extension; expected .ply, .xyz, .obj or .off");
  }
  throw InputError(path.string() + ": unknown file type '" + extension + "'; expected .ply, .xyz, .obj or .off");
}

std::vector<double> PointFile::read_face_scalar(std::string_view name) const {
  throw InputError("face attribute '" + std::string(name) + "': this file has no face attributes");
}

void PointFile::write_indexed_normals(std::span<const double> xyz) {
  const std::size_t expected = indexed_normals().xyz.size();
  if (xyz.size() != expected) {
    throw std::invalid_argument("write_indexed_normals: " + std::to_string(xyz.size()) + " values for " +
                                std::to_string(expected / 3) + " normals");
  }
  // A format without indexed normals has none to write: only the empty write fits.
}

namespace {

// Throws read_scalar's message for the first of `names` that is not a scalar attribute,
// so that a vec3 write changes nothing unless all three exist.
void check_scalars(const PointFile& file, const std::array<std::string, 3>& names) {
  const auto all = file.attributes();
  for (const auto& name : names) {
    const auto it = std::find_if(all.begin(), all.end(), [&](const auto& info) { return info.name == name; });
    if (it == all.end() || it->is_list) (void)file.read_scalar(name);
  }
}

}  // namespace

std::vector<double> PointFile::read_vec3(const std::array<std::string, 3>& names) const {
  const std::array<std::vector<double>, 3> columns{read_scalar(names[0]), read_scalar(names[1]), read_scalar(names[2])};
  const std::size_t count = point_count();
  std::vector<double> out(3 * count);
  for (std::size_t i = 0; i < count; ++i) {
    for (std::size_t axis = 0; axis < 3; ++axis) out[3 * i + axis] = columns[axis][i];
  }
  return out;
}

void PointFile::write_vec3(const std::array<std::string, 3>& names, std::span<const double> xyz) {
  const std::size_t count = point_count();
  if (xyz.size() != 3 * count) {
    throw std::invalid_argument("write_vec3: " + std::to_string(xyz.size()) + " values for " + std::to_string(count) +
                                " points");
  }
  // Check all three names before changing anything; read_scalar throws the message.
  check_scalars(*this, names);
  std::vector<double> column(count);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < count; ++i) column[i] = xyz[3 * i + axis];
    write_scalar(names[axis], column);
  }
}

void PointFile::read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const {
  check_index_range(begin, out.size(), point_count(), "PointFile: points");
  const std::vector<double> all = read_scalar(name);
  std::copy_n(all.begin() + static_cast<std::ptrdiff_t>(begin), out.size(), out.begin());
}

void PointFile::write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) {
  check_index_range(begin, values.size(), point_count(), "PointFile: points");
  std::vector<double> all = read_scalar(name);
  std::copy(values.begin(), values.end(), all.begin() + static_cast<std::ptrdiff_t>(begin));
  write_scalar(name, all);
}

void PointFile::read_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                                std::span<double> xyz) const {
  const std::size_t count = xyz.size() / 3;
  std::vector<double> column(count);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    read_scalar_range(names[axis], begin, column);
    for (std::size_t i = 0; i < count; ++i) xyz[3 * i + axis] = column[i];
  }
}

void PointFile::write_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                                 std::span<const double> xyz) {
  const std::size_t count = xyz.size() / 3;
  check_scalars(*this, names);
  std::vector<double> column(count);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < count; ++i) column[i] = xyz[3 * i + axis];
    write_scalar_range(names[axis], begin, column);
  }
}

void PointFile::write_positions(HugePageVector<double>&& xyz) {
  write_vec3({"x", "y", "z"}, xyz);
  HugePageVector<double>().swap(xyz);
}

std::vector<double> read_vec3(const PointFile& file, const std::array<std::string, 3>& names) {
  return file.read_vec3(names);
}

void write_vec3(PointFile& file, const std::array<std::string, 3>& names, std::span<const double> xyz) {
  file.write_vec3(names, xyz);
}

std::vector<std::string> PointFile::add_float_attribute(const std::string& name, std::size_t) {
  throw InputError("this format (" + describe() + ") cannot hold a new attribute '" + name + "'; .ply and .vdb can");
}

}  // namespace probedeform::io
