#include "mesh/mesh_repair.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <utility>

namespace probedeform::mesh {

namespace {

// Exact position equality as a hash key; -0 and +0 are the same position.
struct PositionKey {
  std::uint64_t x, y, z;
  bool operator==(const PositionKey&) const = default;
};

PositionKey key_of(const Vec3& v) {
  auto bits = [](double d) { return std::bit_cast<std::uint64_t>(d == 0.0 ? 0.0 : d); };
  return {bits(v.x()), bits(v.y()), bits(v.z())};
}

struct PositionHash {
  std::size_t operator()(const PositionKey& k) const {
    std::uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
    h ^= k.y + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
    h ^= k.z + 0x85EBCA77C2B2AE63ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

// Per input vertex, the first input vertex at the same position.
std::vector<std::uint32_t> weld_targets(const TriangleMesh& mesh, std::size_t& duplicates) {
  std::unordered_map<PositionKey, std::uint32_t, PositionHash> first;
  first.reserve(mesh.vertices.size());
  std::vector<std::uint32_t> target(mesh.vertices.size());
  for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
    const auto [it, inserted] = first.try_emplace(key_of(mesh.vertices[v]), v);
    target[v] = it->second;
    if (!inserted) ++duplicates;
  }
  return target;
}

bool degenerate(const TriangleMesh& mesh, const Triangle& t) {
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
  return degenerate_triangle(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
}

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

// Edges as one 64-bit key each (lower index in the high half), sorted.
std::size_t count_non_manifold_edges(const std::vector<Triangle>& triangles) {
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * triangles.size());
  for (const Triangle& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const auto [a, b] = std::minmax(t[k], t[(k + 1) % 3]);
      edges.push_back((std::uint64_t{a} << 32) | b);
    }
  }
  std::sort(edges.begin(), edges.end());
  std::size_t count = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i > 2) ++count;
    i = j;
  }
  return count;
}

}  // namespace

bool MeshRepair::has_defects() const {
  return degenerate_triangles || duplicate_vertices || unreferenced_vertices || non_manifold_edges || components > 1;
}

std::string MeshRepair::summary() const {
  std::string text;
  auto add = [&](std::size_t count, const char* what) {
    if (!count) return;
    if (!text.empty()) text += ", ";
    text += std::to_string(count) + " " + what;
  };
  add(degenerate_triangles, degenerate_triangles == 1 ? "degenerate face left out" : "degenerate faces left out");
  add(duplicate_vertices, duplicate_vertices == 1 ? "duplicate vertex welded" : "duplicate vertices welded");
  add(unreferenced_vertices,
      unreferenced_vertices == 1 ? "vertex in no face (deformed alone)" : "vertices in no face (deformed alone)");
  add(non_manifold_edges, non_manifold_edges == 1 ? "non-manifold edge" : "non-manifold edges");
  if (components > 1) add(components, "components");
  return text;
}

MeshRepair repair_mesh(const TriangleMesh& mesh) {
  MeshRepair repair;
  const std::vector<std::uint32_t> weld = weld_targets(mesh, repair.duplicate_vertices);
  // Usable triangles over the weld targets, then a numbering of the vertices they use,
  // in input order.
  std::vector<Triangle> usable;
  for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& source = mesh.triangles[f];
    const Triangle t = {weld[source[0]], weld[source[1]], weld[source[2]]};
    if (degenerate(mesh, t)) {
      ++repair.degenerate_triangles;
      continue;
    }
    usable.push_back(t);
    repair.source_triangle.push_back(f);
  }
  std::vector<std::uint32_t> compact(mesh.vertices.size(), kNotSolved);
  for (const Triangle& t : usable) {
    for (std::uint32_t v : t) compact[v] = 0;
  }
  for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
    if (compact[v] == kNotSolved) continue;
    compact[v] = static_cast<std::uint32_t>(repair.welded.vertices.size());
    repair.welded.vertices.push_back(mesh.vertices[v]);
  }
  repair.welded.triangles.reserve(usable.size());
  for (const Triangle& t : usable) repair.welded.triangles.push_back({compact[t[0]], compact[t[1]], compact[t[2]]});
  repair.welded_index.resize(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    repair.welded_index[v] = compact[weld[v]];
    if (repair.welded_index[v] == kNotSolved) ++repair.unreferenced_vertices;
  }
  repair.non_manifold_edges = count_non_manifold_edges(repair.welded.triangles);
  // Components by union-find over the usable triangles.
  std::vector<std::uint32_t> parent(repair.welded.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const Triangle& t : repair.welded.triangles) {
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t a = find_root(parent, t[0]), b = find_root(parent, t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  repair.component.resize(parent.size());
  std::vector<std::uint32_t> id_of_root(parent.size(), kNotSolved);
  for (std::uint32_t v = 0; v < parent.size(); ++v) {
    const std::uint32_t root = find_root(parent, v);
    if (id_of_root[root] == kNotSolved) id_of_root[root] = static_cast<std::uint32_t>(repair.components++);
    repair.component[v] = id_of_root[root];
  }
  return repair;
}

}  // namespace probedeform::mesh
