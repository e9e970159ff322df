#pragma once
// A point file's faces as the mesh code takes them: polygons fanned into triangles
// (v0 v1 v2, v0 v2 v3, ...), each triangle with its polygon so that per-face attributes
// reach it. A polygon of fewer than three corners (a PLY "face" may say so) has none.
#include <cstddef>
#include <span>
#include <vector>

#include "io/point_file.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform {

struct FileMesh {
  mesh::TriangleMesh mesh;              // no triangles for a point cloud
  std::vector<std::size_t> polygon_of;  // per triangle
};

// `xyz`: the file's positions (3N), which become the mesh's vertices.
FileMesh file_mesh(const io::PointFile& file, std::span<const double> xyz);

}  // namespace probedeform
