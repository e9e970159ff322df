#pragma once
// The meshes of the mesh-deformer benchmarks (bench/arap_bench.cpp, bench/cgal_arap_bench.cpp,
// run by bench/arap_bench.sh): any mesh file, as it is, refined by Loop subdivision, or
// refined by uniform subdivision until it has at least the number of vertices asked for.
// Both programs build the same meshes with the same names, and pose them with the same
// rig, from this header.
//
// Uniform subdivision of order n splits every edge into n equal segments and every
// triangle into n² (the 1-to-4 midpoint subdivision is n = 2; k midpoint steps are
// n = 2^k: the same vertices and triangles, numbered differently). A single step of any
// order lets the benchmark land near 10k, 25k, ... vertices, where midpoint steps alone
// jump by 4x (tentacle.ply: 1938, 7746, 30978, 123906, 495618 vertices). The new vertices
// lie on the flat faces, so the refined mesh has the coarse one's shape; only the solve's
// size changes. Loop subdivision (subdivide_loop) smooths as it refines, as a modeller's
// subdivided mesh is.
//
// BenchMeshOptions are the options both programs take to choose them (--mesh, --rig,
// --vertices, --loop), with the same defaults: the bundled files under
// PROBEDEFORM_SOURCE_DIR (set by bench/CMakeLists.txt).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include <CLI/CLI.hpp>

#include "io/point_file.hpp"
#include "io/polygons.hpp"
#include "mesh/triangle_mesh.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

#ifndef PROBEDEFORM_SOURCE_DIR
#define PROBEDEFORM_SOURCE_DIR "."
#endif

namespace probedeform::bench {

// Any mesh file the library reads (.ply with faces, .obj, .off; io::load_point_file):
// its x, y, z and its polygons fanned into triangles (v0, vk, vk+1). Throws InputError
// naming the file if it has no faces.
inline mesh::TriangleMesh load_mesh_file(const std::filesystem::path& path) {
  const std::unique_ptr<io::PointFile> file = io::load_point_file(path);
  const io::Polygons polygons = file->polygons();
  if (polygons.size() == 0) throw InputError(path.string() + ": no faces: a mesh is needed (.ply, .obj, .off)");
  const std::vector<double> xyz = file->read_vec3({"x", "y", "z"});
  mesh::TriangleMesh mesh;
  mesh.vertices.resize(xyz.size() / 3);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    mesh.vertices[v] = Vec3(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
  }
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const std::size_t first = polygons.offsets[f];
    for (std::size_t k = first + 1; k + 1 < polygons.offsets[f + 1]; ++k) {
      mesh.triangles.push_back({polygons.indices[first], polygons.indices[k], polygons.indices[k + 1]});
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

// One step of Loop subdivision (Loop 1987): every triangle split into four at its edges'
// new vertices, at 3/8 of each end and 1/8 of each opposite vertex (the midpoint on a
// boundary edge); an old vertex of valence n moves to (1 - n β) v + β Σ neighbours,
// β = (5/8 - (3/8 + cos(2π/n) / 4)²) / n, or to 3/4 v + 1/8 of its two boundary neighbours
// on a boundary. V + E vertices, 4 F triangles: the old vertices first, then one per edge
// in order of first use. A smooth surface near the coarse one, as CGAL's
// Subdivision_method_3::Loop_subdivision makes it.
inline mesh::TriangleMesh subdivide_loop(const mesh::TriangleMesh& mesh) {
  const std::size_t old_count = mesh.vertices.size();
  struct Edge {
    std::uint32_t vertex;       // the new vertex
    std::uint32_t opposite[2];  // the faces' third vertices
    int faces;
  };
  std::unordered_map<std::uint64_t, Edge> edges;
  edges.reserve(3 * mesh.triangles.size());
  std::vector<std::uint64_t> edge_order;  // keys in order of first use
  std::vector<std::array<std::uint32_t, 3>> face_edges(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const mesh::Triangle& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t key = detail::edge_key(t[k], t[(k + 1) % 3]);
      const auto [it, inserted] = edges.try_emplace(
          key, Edge{static_cast<std::uint32_t>(old_count + edge_order.size()), {t[(k + 2) % 3], 0}, 1});
      if (inserted) {
        edge_order.push_back(key);
      } else if (it->second.faces++ == 1) {
        it->second.opposite[1] = t[(k + 2) % 3];
      }
      face_edges[f][k] = it->second.vertex;
    }
  }
  mesh::TriangleMesh out;
  out.vertices.resize(old_count + edge_order.size());
  std::vector<Vec3> ring(old_count, Vec3::Zero()), boundary_ring(old_count, Vec3::Zero());
  std::vector<int> valence(old_count, 0), boundary_valence(old_count, 0);
  for (std::size_t e = 0; e < edge_order.size(); ++e) {
    const std::uint64_t key = edge_order[e];
    const auto a = static_cast<std::uint32_t>(key >> 32), b = static_cast<std::uint32_t>(key & 0xffffffffU);
    const Edge& edge = edges.at(key);
    const Vec3 &pa = mesh.vertices[a], &pb = mesh.vertices[b];
    const bool interior = edge.faces == 2;
    Vec3 position = 0.5 * (pa + pb);
    if (interior)
      position = 0.375 * (pa + pb) + 0.125 * (mesh.vertices[edge.opposite[0]] + mesh.vertices[edge.opposite[1]]);
    out.vertices[edge.vertex] = position;
    ring[a] += pb;
    ring[b] += pa;
    ++valence[a];
    ++valence[b];
    if (!interior) {
      boundary_ring[a] += pb;
      boundary_ring[b] += pa;
      ++boundary_valence[a];
      ++boundary_valence[b];
    }
  }
  for (std::size_t v = 0; v < old_count; ++v) {
    const Vec3& p = mesh.vertices[v];
    if (boundary_valence[v] == 2) {
      out.vertices[v] = 0.75 * p + 0.125 * boundary_ring[v];
    } else if (boundary_valence[v] > 0 || valence[v] < 3) {
      out.vertices[v] = p;  // a non-manifold or isolated corner stays
    } else {
      const double n = valence[v];
      const double c = 0.375 + 0.25 * std::cos(2.0 * std::numbers::pi / n);
      const double beta = (0.625 - c * c) / n;
      out.vertices[v] = (1.0 - n * beta) * p + beta * ring[v];
    }
  }
  out.triangles.reserve(4 * mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const mesh::Triangle& t = mesh.triangles[f];
    const auto& m = face_edges[f];  // m[k] on edge t[k] -> t[k + 1]
    out.triangles.push_back({t[0], m[0], m[2]});
    out.triangles.push_back({t[1], m[1], m[0]});
    out.triangles.push_back({t[2], m[2], m[1]});
    out.triangles.push_back({m[0], m[1], m[2]});
  }
  return out;
}

struct BenchMesh {
  std::string name;  // the file's stem, then "_n4" (uniform order 4) or "_loop1" (one Loop step)
  mesh::TriangleMesh mesh;
};

// For each vertex count asked for, the lowest uniform subdivision order that reaches it;
// counts that give the same order give one mesh. In increasing order of size.
inline std::vector<BenchMesh> uniform_meshes(const std::filesystem::path& path, const mesh::TriangleMesh& base,
                                             const std::vector<std::size_t>& vertex_counts) {
  std::vector<int> orders;
  for (const std::size_t count : vertex_counts) {
    int n = 1;
    while (subdivided_vertex_count(base, n) < count) ++n;
    if (std::find(orders.begin(), orders.end(), n) == orders.end()) orders.push_back(n);
  }
  std::sort(orders.begin(), orders.end());
  std::vector<BenchMesh> meshes;
  for (const int n : orders) {
    meshes.push_back({path.stem().string() + "_n" + std::to_string(n), subdivide_uniform(base, n)});
  }
  return meshes;
}

// The file at each Loop level asked for (0: the file as it is), in increasing order.
inline std::vector<BenchMesh> loop_meshes(const std::filesystem::path& path, const mesh::TriangleMesh& base,
                                          std::vector<int> levels) {
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  std::vector<BenchMesh> meshes;
  mesh::TriangleMesh current = base;
  int level = 0;
  for (const int wanted : levels) {
    while (level < wanted) {
      current = subdivide_loop(current);
      ++level;
    }
    meshes.push_back({path.stem().string() + (level == 0 ? "" : "_loop" + std::to_string(level)), current});
  }
  return meshes;
}

// A rig for any mesh, for meshes that come without one: along the bounding box's longest
// axis, a probe "base" at one end that stays and a probe "tip" at the other that turns
// about a perpendicular axis (720° from frame 1 to 48, as tentacle_swirl.json does). Each
// sits on a vertex: the one nearest the mean of the vertices within a tenth of the length
// of its end, so that its constraint radius (0.15 of the length) holds a patch of the
// surface there. Radii 0.5 of the length.
inline std::string fitted_rig_json(const mesh::TriangleMesh& mesh) {
  Vec3 low = Vec3::Constant(std::numeric_limits<double>::infinity()), high = -low;
  for (const Vec3& v : mesh.vertices) {
    low = low.cwiseMin(v);
    high = high.cwiseMax(v);
  }
  Eigen::Index axis = 0;
  const double length = (high - low).maxCoeff(&axis);
  auto end_vertex = [&](double end) {
    Vec3 sum = Vec3::Zero();
    std::size_t count = 0;
    for (const Vec3& v : mesh.vertices) {
      if (std::abs(v[axis] - end) <= 0.1 * length) {
        sum += v;
        ++count;
      }
    }
    const Vec3 mean = sum / static_cast<double>(std::max<std::size_t>(count, 1));
    Vec3 nearest = mesh.vertices.front();
    for (const Vec3& v : mesh.vertices) {
      if (std::abs(v[axis] - end) <= 0.1 * length && (v - mean).squaredNorm() < (nearest - mean).squaredNorm()) {
        nearest = v;
      }
    }
    return nearest;
  };
  const Vec3 base = end_vertex(low[axis]), tip = end_vertex(high[axis]);
  Vec3 turn = Vec3::Zero();
  turn[(axis + 1) % 3] = 1.0;
  auto vec = [](const Vec3& v) {
    char text[128];
    std::snprintf(text, sizeof text, "[%.17g, %.17g, %.17g]", v.x(), v.y(), v.z());
    return std::string(text);
  };
  const std::string radii =
      "\"radius\": " + std::to_string(0.5 * length) + ", \"constraint_radius\": " + std::to_string(0.15 * length);
  return "{ \"version\": 1, \"blend\": \"lie\", \"weights\": { \"mode\": \"inverse\", \"power\": 2 },\n"
         "  \"probes\": [\n"
         "    { \"name\": \"base\", " +
         radii + ", \"rest\": { \"position\": " + vec(base) +
         " } },\n"
         "    { \"name\": \"tip\", " +
         radii + ", \"rest\": { \"position\": " + vec(tip) +
         " },\n"
         "      \"keys\": [ { \"frame\": 1, \"pose\": { \"rotate\": { \"axis\": " +
         vec(turn) +
         ", \"degrees\": 0 } } },\n"
         "                { \"frame\": 48, \"pose\": { \"rotate\": { \"axis\": " +
         vec(turn) +
         ", \"degrees\": 720 } } } ] }\n"
         "  ] }\n";
}

// The meshes to time, the rig that poses them and how to refine them. The defaults: the
// bundled tentacle under PROBEDEFORM_SOURCE_DIR (set by bench/CMakeLists.txt), uniformly
// subdivided to 10k .. 200k vertices and posed by its swirl rig. Another --mesh is timed
// as it is (or at the --loop levels, or the --vertices counts), posed by --rig or, without
// one, by fitted_rig_json.
struct BenchMeshOptions {
  std::filesystem::path mesh = std::filesystem::path(PROBEDEFORM_SOURCE_DIR) / "assets/tentacle.ply";
  std::filesystem::path rig;
  std::vector<std::size_t> vertex_counts;
  std::vector<int> loop_levels;

  // --mesh, --rig, --vertices and --loop, writing into this (which must outlive app.parse).
  void add_to(CLI::App& app) {
    app.add_option("--mesh", mesh, "mesh file (.ply with faces, .obj, .off)")->check(CLI::ExistingFile);
    app.add_option("--rig", rig, "rig JSON (default: the tentacle's swirl, or a rig fitted to --mesh)")
        ->check(CLI::ExistingFile);
    auto* vertices =
        app.add_option("--vertices", vertex_counts, "uniformly subdivide to these vertex counts (one mesh per order)")
            ->delimiter(',')
            ->check(CLI::PositiveNumber);
    app.add_option("--loop", loop_levels, "Loop subdivision levels to time (0: the mesh as it is)")
        ->delimiter(',')
        ->check(CLI::NonNegativeNumber)
        ->excludes(vertices);
  }

  bool default_mesh() const {
    return std::filesystem::equivalent(mesh, std::filesystem::path(PROBEDEFORM_SOURCE_DIR) / "assets/tentacle.ply");
  }

  std::vector<BenchMesh> meshes() const {
    const mesh::TriangleMesh base = load_mesh_file(mesh);
    if (!loop_levels.empty()) return loop_meshes(mesh, base, loop_levels);
    if (!vertex_counts.empty()) return uniform_meshes(mesh, base, vertex_counts);
    if (default_mesh()) return uniform_meshes(mesh, base, {10'000, 25'000, 50'000, 100'000, 200'000});
    return {{mesh.stem().string(), base}};
  }

  // The rig: --rig, the tentacle's swirl for the bundled tentacle, else one fitted to the
  // mesh file (before any subdivision, so that every level is posed alike).
  Rig load() const {
    if (!rig.empty()) return load_rig(rig);
    if (default_mesh()) {
      return load_rig(std::filesystem::path(PROBEDEFORM_SOURCE_DIR) / "assets/rigs/tentacle_swirl.json");
    }
    return parse_rig(fitted_rig_json(load_mesh_file(mesh)), "rig fitted to " + mesh.string());
  }

  // What names the rig in the programs' first line.
  std::string rig_name() const {
    if (!rig.empty()) return rig.filename().string();
    return default_mesh() ? "tentacle_swirl.json" : "fitted to the mesh";
  }
};

}  // namespace probedeform::bench
