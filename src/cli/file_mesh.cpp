#include "cli/file_mesh.hpp"

namespace probedeform {

FileMesh file_mesh(const io::PointFile& file, std::span<const double> xyz) {
  FileMesh result;
  const io::Polygons polygons = file.polygons();
  result.mesh.vertices.resize(xyz.size() / 3);
  for (std::size_t v = 0; v < result.mesh.vertices.size(); ++v) {
    result.mesh.vertices[v] = Vec3(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
  }
  for (std::size_t p = 0; p < polygons.size(); ++p) {
    const std::uint32_t* corner = polygons.indices.data() + polygons.offsets[p];
    for (std::size_t k = 2; k < polygons.corners(p); ++k) {
      result.mesh.triangles.push_back({corner[0], corner[k - 1], corner[k]});
      result.polygon_of.push_back(p);
    }
  }
  return result;
}

}  // namespace probedeform
