#include "mesh/face_stiffness.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include <Eigen/SVD>

#include "util/error.hpp"

namespace probedeform::mesh {

namespace {

// The tetrahedron's edge matrix, or nothing for a degenerate triangle.
std::optional<Mat3> edge_matrix(const Vec3& v0, const Vec3& v1, const Vec3& v2) {
  if (degenerate_triangle(v0, v1, v2)) return std::nullopt;
  return tetrahedron_edges(v0, v1, v2);
}

}  // namespace

std::vector<double> stiffness_from_vertices(const TriangleMesh& mesh, std::span<const double> vertex_values) {
  std::vector<double> stiffness(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    stiffness[f] = (vertex_values[t[0]] + vertex_values[t[1]] + vertex_values[t[2]]) / 3.0;
  }
  return stiffness;
}

std::vector<double> face_strain(const TriangleMesh& rest, std::span<const Vec3> pose) {
  std::vector<double> strain(rest.triangles.size(), 0.0);
  for (std::size_t f = 0; f < rest.triangles.size(); ++f) {
    const Triangle& t = rest.triangles[f];
    const auto before = edge_matrix(rest.vertices[t[0]], rest.vertices[t[1]], rest.vertices[t[2]]);
    const auto after = edge_matrix(pose[t[0]], pose[t[1]], pose[t[2]]);
    if (!before || !after) continue;
    const Mat3 gradient = *after * before->inverse();
    const Vec3 sigma = Eigen::JacobiSVD<Mat3>(gradient).singularValues();
    strain[f] = sigma.array().log().matrix().norm();
  }
  return strain;
}

std::vector<double> learn_stiffness(const TriangleMesh& rest, std::span<const std::vector<Vec3>> examples) {
  std::vector<double> largest(rest.triangles.size(), 0.0);
  for (std::size_t k = 0; k < examples.size(); ++k) {
    if (examples[k].size() != rest.vertices.size()) {
      throw InputError("example " + std::to_string(k + 1) + ": " + std::to_string(examples[k].size()) +
                       " vertices, the mesh has " + std::to_string(rest.vertices.size()));
    }
    const std::vector<double> strain = face_strain(rest, examples[k]);
    for (std::size_t f = 0; f < strain.size(); ++f) largest[f] = std::max(largest[f], strain[f]);
  }
  double mean = 0.0;
  for (double s : largest) mean += s;
  mean /= static_cast<double>(std::max<std::size_t>(1, largest.size()));
  std::vector<double> stiffness(largest.size(), 1.0);
  if (mean > 0.0) {
    for (std::size_t f = 0; f < largest.size(); ++f) stiffness[f] = mean / (mean + largest[f]);
  }
  return stiffness;
}

}  // namespace probedeform::mesh
