#pragma once
// The meshes of the mesh-deformer benchmarks (bench/arap_bench.cpp, bench/cgal_arap_bench.cpp,
// run by bench/arap_bench.sh): a bundled PLY mesh, refined by uniform subdivision until it
// has at least the number of vertices asked for. Both programs build the same meshes with
// the same names from this header.
//
// Uniform subdivision of order n splits every edge into n equal segments and every
// triangle into n² (the 1-to-4 midpoint subdivision is n = 2; k midpoint steps are
// n = 2^k: the same vertices and triangles, numbered differently). A single step of any order lets the benchmark land
// near 10k, 25k, ... vertices, where midpoint steps alone jump by 4x (tentacle.ply: 1938, 7746, 30978, 123906, 495618
// vertices). The new vertices lie on the flat faces, so the refined mesh has the coarse one's shape; only the solve's
// size changes.
//
// BenchMeshOptions are the options both programs take to choose them (--mesh, --rig,
// --vertices), with the same defaults: the bundled files under PROBEDEFORM_SOURCE_DIR
// (set by bench/CMakeLists.txt).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

#include <CLI/CLI.hpp>

#include "io/ply.hpp"
#include "mesh/triangle_mesh.hpp"
#include "util/error.hpp"

#ifndef PROBEDEFORM_SOURCE_DIR
#define PROBEDEFORM_SOURCE_DIR "."
#endif

namespace probedeform::bench {

// The "vertex" element's x, y, z and the "face" element's "vertex_indices" of a PLY
// file, polygons fanned into triangles (v0, vk, vk+1). Throws InputError if the file has
// no faces or a face index is out of range.
inline mesh::TriangleMesh load_ply_mesh(const std::filesystem::path& path) {
  const io::PlyFile file = io::PlyFile::load(path);
  const std::vector<double> xyz = file.read_vec3({"x", "y", "z"});
  mesh::TriangleMesh mesh;
  mesh.vertices.resize(xyz.size() / 3);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    mesh.vertices[v] = Vec3(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
  }
  const io::PlyElement* faces = file.find_element("face");
  const io::PlyProperty* indices = faces ? faces->find("vertex_indices") : nullptr;
  if (indices == nullptr || !indices->is_list() || faces->count() == 0) {
    throw InputError(path.string() + ": no \"face\" element with a \"vertex_indices\" list");
  }
  const std::vector<double> values = indices->values().to_doubles();
  const std::span<const std::uint64_t> offsets = indices->offsets();
  auto index = [&](std::uint64_t k) {
    const double i = values[k];
    if (!(i >= 0.0 && i < static_cast<double>(mesh.vertices.size()))) {
      throw InputError(path.string() + ": face index " + std::to_string(i) + " out of range");
    }
    return static_cast<std::uint32_t>(i);
  };
  for (std::size_t f = 0; f < faces->count(); ++f) {
    for (std::uint64_t k = offsets[f] + 1; k + 1 < offsets[f + 1]; ++k) {
      mesh.triangles.push_back({index(offsets[f]), index(k), index(k + 1)});
    }
  }
  return mesh;
}

namespace detail {

inline std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
}

inline std::size_t edge_count(const mesh::TriangleMesh& mesh) {
  std::unordered_map<std::uint64_t, bool> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (const mesh::Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) edges.emplace(edge_key(t[k], t[(k + 1) % 3]), true);
  }
  return edges.size();
}

}  // namespace detail

// Vertices after uniform subdivision of order n: V + E (n - 1) + F (n - 1)(n - 2) / 2.
inline std::size_t subdivided_vertex_count(const mesh::TriangleMesh& mesh, int n) {
  const auto m = static_cast<std::size_t>(n);
  return mesh.vertices.size() + detail::edge_count(mesh) * (m - 1) + mesh.triangles.size() * (m - 1) * (m - 2) / 2;
}

// Uniform subdivision of order n >= 1 (n = 1: a copy). Edges shared by two triangles
// share their new vertices, so a closed mesh stays closed; windings are kept. Vertices
// come in the order: the old ones, each edge's n - 1 (edges in order of first use), each
// triangle's interior ones.
inline mesh::TriangleMesh subdivide_uniform(const mesh::TriangleMesh& mesh, int n) {
  mesh::TriangleMesh out;
  out.vertices = mesh.vertices;
  const auto steps = static_cast<std::uint32_t>(n);
  // Per undirected edge: the index of its first new vertex, counted from its lower end.
  std::unordered_map<std::uint64_t, std::uint32_t> edge_first;
  edge_first.reserve(3 * mesh.triangles.size());
  // The vertex `step` of n along edge a -> b (0 < step < n).
  auto on_edge = [&](std::uint32_t a, std::uint32_t b, std::uint32_t step) {
    const auto [it, inserted] =
        edge_first.try_emplace(detail::edge_key(a, b), static_cast<std::uint32_t>(out.vertices.size()));
    if (inserted) {
      const std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
      for (std::uint32_t k = 1; k < steps; ++k) {
        const double u = static_cast<double>(k) / n;
        out.vertices.push_back((1.0 - u) * mesh.vertices[lo] + u * mesh.vertices[hi]);
      }
    }
    return it->second + (a < b ? step : steps - step) - 1;
  };
  std::vector<std::uint32_t> grid;  // (i, j) with i + j <= n: P = a + i/n (b - a) + j/n (c - a)
  for (const mesh::Triangle& t : mesh.triangles) {
    const auto [a, b, c] = t;
    grid.assign(static_cast<std::size_t>((steps + 1) * (steps + 1)), 0);
    auto at = [&](std::uint32_t i, std::uint32_t j) -> std::uint32_t& { return grid[i * (steps + 1) + j]; };
    for (std::uint32_t i = 0; i <= steps; ++i) {
      for (std::uint32_t j = 0; i + j <= steps; ++j) {
        std::uint32_t& v = at(i, j);
        if (i == 0 && j == 0)
          v = a;
        else if (i == steps)
          v = b;
        else if (j == steps)
          v = c;
        else if (j == 0)
          v = on_edge(a, b, i);
        else if (i == 0)
          v = on_edge(a, c, j);
        else if (i + j == steps)
          v = on_edge(b, c, j);
        else {
          v = static_cast<std::uint32_t>(out.vertices.size());
          const double u = static_cast<double>(i) / n, w = static_cast<double>(j) / n;
          out.vertices.push_back(mesh.vertices[a] + u * (mesh.vertices[b] - mesh.vertices[a]) +
                                 w * (mesh.vertices[c] - mesh.vertices[a]));
        }
      }
    }
    for (std::uint32_t i = 0; i < steps; ++i) {
      for (std::uint32_t j = 0; i + j < steps; ++j) {
        out.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < steps) out.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
    }
  }
  return out;
}

struct BenchMesh {
  std::string name;  // "tentacle_n4": the file's stem and the subdivision order
  int order = 1;
  mesh::TriangleMesh mesh;
};

// For each vertex count asked for, the lowest subdivision order that reaches it; counts
// that give the same order give one mesh. In increasing order of size.
inline std::vector<BenchMesh> bench_meshes(const std::filesystem::path& path, std::vector<std::size_t> vertex_counts) {
  const mesh::TriangleMesh base = load_ply_mesh(path);
  std::vector<int> orders;
  for (const std::size_t count : vertex_counts) {
    int n = 1;
    while (subdivided_vertex_count(base, n) < count) ++n;
    if (std::find(orders.begin(), orders.end(), n) == orders.end()) orders.push_back(n);
  }
  std::sort(orders.begin(), orders.end());
  std::vector<BenchMesh> meshes;
  for (const int n : orders) {
    meshes.push_back({path.stem().string() + "_n" + std::to_string(n), n, subdivide_uniform(base, n)});
  }
  return meshes;
}

// The mesh to refine, the rig that poses it and the vertex counts to refine it to.
struct BenchMeshOptions {
  std::filesystem::path mesh = std::filesystem::path(PROBEDEFORM_SOURCE_DIR) / "assets/tentacle.ply";
  std::filesystem::path rig = std::filesystem::path(PROBEDEFORM_SOURCE_DIR) / "assets/rigs/tentacle_swirl.json";
  std::vector<std::size_t> vertex_counts = {10'000, 25'000, 50'000, 100'000, 200'000};

  // --mesh, --rig and --vertices, writing into this (which must outlive app.parse).
  void add_to(CLI::App& app) {
    app.add_option("--mesh", mesh, "PLY mesh to subdivide")->check(CLI::ExistingFile);
    app.add_option("--rig", rig, "rig JSON")->check(CLI::ExistingFile);
    app.add_option("--vertices", vertex_counts, "vertex counts to reach (one mesh per subdivision order)")
        ->delimiter(',');
  }
};

}  // namespace probedeform::bench
