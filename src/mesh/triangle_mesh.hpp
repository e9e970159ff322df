#pragma once
// A triangle mesh as the mesh deformer sees it: rest positions and triangles by vertex
// index. Files' polygons are fanned into triangles before they get here.
#include <algorithm>
#include <array>
#include <cmath>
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

// Too thin to invert or to take cotangents of: area below 1e-12 of the longest edge
// squared. Written so that NaN or infinite positions count as degenerate too.
inline bool degenerate_triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  const double area = 0.5 * (b - a).cross(c - a).norm();
  return !(std::isfinite(longest) && area > 1e-12 * longest);
}

// The edge matrix [b - a, c - a, g - a] of a triangle's tetrahedron, with the ghost
// vertex g = centroid + n̂ sqrt(2 area) (deformation transfer; math.md "Mesh-based
// deformer"). Invertible unless degenerate_triangle(a, b, c).
inline Mat3 tetrahedron_edges(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 normal2a = (b - a).cross(c - a);  // |.| = 2 area
  const double twice_area = normal2a.norm();
  Mat3 e;
  e.col(0) = b - a;
  e.col(1) = c - a;
  e.col(2) = (a + b + c) / 3.0 + normal2a / twice_area * std::sqrt(twice_area) - a;
  return e;
}

}  // namespace probedeform::mesh
