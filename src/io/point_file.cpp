#include "io/point_file.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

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
  // Named in the spec (shared/spec/cli.md) but not read by this build yet.
  if (extension == ".vdb" || extension == ".obj" || extension == ".off") {
    throw UnsupportedError(path.string() + ": " + extension + " files are not supported yet");
  }
  if (extension.empty()) {
    throw InputError(path.string() + ": no file extension; expected .ply or .xyz");
  }
  throw InputError(path.string() + ": unknown file type '" + extension + "'; expected .ply or .xyz");
}

std::vector<double> read_vec3(const PointFile& file, const std::array<std::string, 3>& names) {
  const std::array<std::vector<double>, 3> columns{
      file.read_scalar(names[0]), file.read_scalar(names[1]), file.read_scalar(names[2])};
  const std::size_t count = file.point_count();
  std::vector<double> out(3 * count);
  for (std::size_t i = 0; i < count; ++i) {
    for (std::size_t axis = 0; axis < 3; ++axis) out[3 * i + axis] = columns[axis][i];
  }
  return out;
}

void write_vec3(PointFile& file, const std::array<std::string, 3>& names,
                std::span<const double> xyz) {
  const std::size_t count = file.point_count();
  if (xyz.size() != 3 * count) {
    throw std::invalid_argument("write_vec3: " + std::to_string(xyz.size()) + " values for " +
                                std::to_string(count) + " points");
  }
  // Check all three names before changing anything; read_scalar throws the message.
  const auto attributes = file.attributes();
  for (const auto& name : names) {
    const auto it = std::find_if(attributes.begin(), attributes.end(),
                                 [&](const auto& info) { return info.name == name; });
    if (it == attributes.end() || it->is_list) (void)file.read_scalar(name);
  }
  std::vector<double> column(count);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < count; ++i) column[i] = xyz[3 * i + axis];
    file.write_scalar(names[axis], column);
  }
}

}  // namespace probedeform::io
