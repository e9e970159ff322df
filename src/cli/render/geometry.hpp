#pragma once
// What `render` draws of its input file: the points, the polygons fanned into triangles
// (v0 v1 v2, v0 v2 v3, ...) with each triangle's polygon, so that per-face attributes reach
// the triangles, and a Gaussian-splat file's splats.
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cli/render/splats.hpp"
#include "io/point_file.hpp"
#include "math/types.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::detail {

struct Geometry {
  std::vector<double> rest;  // 3N, interleaved
  mesh::TriangleMesh mesh;   // vertices = rest; triangles empty for a point cloud
  std::vector<std::size_t> polygon_of;
  std::optional<Splats> splats;  // a Gaussian-splat file's (then there are no triangles)
  bool is_mesh() const { return !mesh.triangles.empty(); }
};

// `path` names the file in errors.
Geometry geometry_of(const io::PointFile& file, const std::string& path);

// 3N interleaved coordinates as N points.
std::vector<Vec3> to_vec3(std::span<const double> xyz);

}  // namespace probedeform::detail
