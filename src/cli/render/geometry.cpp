// `render`'s geometry: the file's positions and its fanned triangles (render_geometry.hpp).
#include "cli/render/geometry.hpp"

#include <utility>

#include "cli/file_mesh.hpp"
#include "pipeline/point_attributes.hpp"

namespace probedeform::detail {

Geometry geometry_of(const io::PointFile& file, const std::string& path) {
  Geometry geometry;
  geometry.rest = file.read_vec3(kPositionNames);
  FileMesh faces = file_mesh(file, geometry.rest);
  if (!faces.mesh.triangles.empty()) {
    geometry.mesh = std::move(faces.mesh);
    geometry.polygon_of = std::move(faces.polygon_of);
  } else {
    geometry.splats = read_splats(file, path);
  }
  return geometry;
}

std::vector<Vec3> to_vec3(std::span<const double> xyz) {
  std::vector<Vec3> points(xyz.size() / 3);
  for (std::size_t i = 0; i < points.size(); ++i) points[i] = Vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return points;
}

}  // namespace probedeform::detail
