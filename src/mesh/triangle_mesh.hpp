#pragma once
// A triangle mesh as the mesh deformer sees it: rest positions and triangles by vertex
// index. Files' polygons are fanned into triangles before they get here.
#include <array>
#include <cstdint>
#include <vector>

#include "math/types.hpp"

namespace probedeform::mesh {

using Triangle = std::array<std::uint32_t, 3>;

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;  // every index < vertices.size()
};

// (v1 - v0) x (v2 - v0): twice the area, along the face normal (right-handed winding).
inline Vec3 area_vector(const TriangleMesh& mesh, const Triangle& t) {
  const Vec3& v0 = mesh.vertices[t[0]];
  return (mesh.vertices[t[1]] - v0).cross(mesh.vertices[t[2]] - v0);
}

inline Vec3 centroid(const TriangleMesh& mesh, const Triangle& t) {
  return (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
}

}  // namespace probedeform::mesh
