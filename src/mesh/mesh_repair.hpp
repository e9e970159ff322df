#pragma once
// What the mesh deformer's solve needs from a mesh that may be broken: vertices at the
// same position welded (a seam must not tear), triangles too thin to invert left out,
// vertices no remaining triangle holds set aside, and components and non-manifold edges
// counted. Reported as one warning line; nothing here throws on a bad mesh.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

inline constexpr std::uint32_t kNotSolved = UINT32_MAX;

struct MeshRepair {
  // Per input vertex: its welded vertex, or kNotSolved if no usable triangle holds it.
  std::vector<std::uint32_t> welded_index;
  // The welded mesh: one vertex per distinct position held by a usable triangle, and the
  // usable triangles in input order, renumbered.
  TriangleMesh welded;
  // Per welded triangle: its index among the input triangles.
  std::vector<std::uint32_t> source_triangle;
  // Per welded vertex: its connected component (0 .. components - 1).
  std::vector<std::uint32_t> component;

  std::size_t degenerate_triangles = 0;   // zero area, slivers, repeated vertices
  std::size_t duplicate_vertices = 0;     // welded onto an earlier one
  std::size_t unreferenced_vertices = 0;  // in no usable triangle
  std::size_t non_manifold_edges = 0;     // held by more than two triangles
  std::size_t components = 0;

  bool has_defects() const;
  // "3 degenerate faces left out, 2 duplicate vertices welded, ..., 2 components", or ""
  std::string summary() const;
};

// A triangle is degenerate when its area is below 1e-12 of its longest edge squared.
MeshRepair repair_mesh(const TriangleMesh& mesh);

}  // namespace probedeform::mesh
