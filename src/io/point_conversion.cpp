#include "io/point_conversion.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "io/column.hpp"

namespace probedeform::io {

namespace {

const std::array<std::string, 3> kPositions = {"x", "y", "z"};
const std::array<std::string, 3> kNormals = {"nx", "ny", "nz"};

bool has_normals(const PointFile& source) {
  return std::all_of(kNormals.begin(), kNormals.end(),
                     [&](const std::string& name) { return source.has_attribute(name); });
}

bool is_xyz_attribute(const std::string& name, bool with_normals) {
  const auto is = [&](const std::array<std::string, 3>& names) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  return is(kPositions) || (with_normals && is(kNormals));
}

}  // namespace

PlyFile ply_from_points(const PointFile& source) {
  if (const auto* ply = dynamic_cast<const PlyFile*>(&source)) return *ply;
  PlyFile out(PlyEncoding::BinaryLittleEndian);
  PlyElement& vertex = out.add_element("vertex", source.point_count());
  for (const AttributeInfo& attribute : source.attributes()) {
    if (attribute.is_list) continue;
    vertex.add_property(attribute.name, Column::from_doubles(attribute.type, source.read_scalar(attribute.name)));
  }
  return out;
}

XyzFile xyz_from_points(const PointFile& source) {
  const std::vector<double> positions = source.read_vec3(kPositions);
  const std::vector<double> normals = has_normals(source) ? source.read_vec3(kNormals) : std::vector<double>{};
  return XyzFile(positions, normals);
}

std::vector<std::string> attributes_lost_in(const PointFile& source, FileFormat target) {
  if (target != FileFormat::Ply && target != FileFormat::Xyz) {
    throw std::invalid_argument("attributes_lost_in: the target must be PLY or XYZ");
  }
  std::vector<std::string> lost;
  if (target == FileFormat::Ply && dynamic_cast<const PlyFile*>(&source) != nullptr) return lost;
  const bool with_normals = has_normals(source);
  for (const AttributeInfo& attribute : source.attributes()) {
    const bool kept = target == FileFormat::Ply ? !attribute.is_list : is_xyz_attribute(attribute.name, with_normals);
    if (!kept) lost.push_back(attribute.name);
  }
  return lost;
}

}  // namespace probedeform::io
