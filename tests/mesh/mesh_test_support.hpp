#pragma once
// Small meshes for the mesh tests: a planar grid and an icosphere. Both are built exactly
// the same way on every run, so a test may refer to a vertex by index.
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh::testing {

// nx by ny cells (nx, ny >= 1) covering [0, size] x [0, size] in the plane z = 0: vertex
// (i, j) (0 <= i <= nx, 0 <= j <= ny) is index j (nx + 1) + i at (i size/nx, j size/ny, 0).
// Each cell is split along its (i, j)-(i+1, j+1) diagonal; every triangle is
// counter-clockwise seen from +z (area_vector along +z). (nx + 1)(ny + 1) vertices,
// 2 nx ny triangles.
inline TriangleMesh grid_mesh(int nx, int ny, double size) {
  TriangleMesh mesh;
  const auto index = [nx](int i, int j) { return static_cast<std::uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      mesh.vertices.emplace_back(size * i / nx, size * j / ny, 0.0);
    }
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  return mesh;
}

// The unit icosahedron with each triangle split into four `subdivisions` times, new
// vertices pushed onto the unit sphere: closed, genus 0, 10·4^s + 2 vertices and
// 20·4^s triangles, wound outwards (area_vector · centroid > 0).
inline TriangleMesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh mesh;
  mesh.vertices = {{-1.0, t, 0.0},  {1.0, t, 0.0},  {-1.0, -t, 0.0}, {1.0, -t, 0.0}, {0.0, -1.0, t},  {0.0, 1.0, t},
                   {0.0, -1.0, -t}, {0.0, 1.0, -t}, {t, 0.0, -1.0},  {t, 0.0, 1.0},  {-t, 0.0, -1.0}, {-t, 0.0, 1.0}};
  for (Vec3& v : mesh.vertices) v.normalize();
  mesh.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoints;
    const auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto [it, inserted] = midpoints.try_emplace(std::minmax(a, b), 0);
      if (inserted) {
        it->second = static_cast<std::uint32_t>(mesh.vertices.size());
        mesh.vertices.push_back((mesh.vertices[a] + mesh.vertices[b]).normalized());
      }
      return it->second;
    };
    std::vector<Triangle> finer;
    finer.reserve(4 * mesh.triangles.size());
    for (const Triangle& f : mesh.triangles) {
      const std::uint32_t ab = midpoint(f[0], f[1]);
      const std::uint32_t bc = midpoint(f[1], f[2]);
      const std::uint32_t ca = midpoint(f[2], f[0]);
      finer.push_back({f[0], ab, ca});
      finer.push_back({f[1], bc, ab});
      finer.push_back({f[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    mesh.triangles = std::move(finer);
  }
  return mesh;
}

}  // namespace probedeform::mesh::testing
