#include "mesh/cotangent_laplacian.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

namespace probedeform::mesh {

SparseMatrix cotangent_laplacian(const TriangleMesh& mesh, const LaplacianOptions& options) {
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  // The matrix's own index type: 16-byte triplets, half the memory traffic of 24-byte
  // ones, which is most of this function's time.
  using Index = SparseMatrix::StorageIndex;
  using Triplet = Eigen::Triplet<double, Index>;
  std::vector<Triplet> triplets;
  triplets.reserve(6 * mesh.triangles.size() + mesh.vertices.size());
  std::vector<bool> in_face(mesh.vertices.size(), false);

  for (const Triangle& t : mesh.triangles) {
    assert(t[0] < mesh.vertices.size() && t[1] < mesh.vertices.size() && t[2] < mesh.vertices.size());
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
    const Vec3& p0 = mesh.vertices[t[0]];
    const Vec3& p1 = mesh.vertices[t[1]];
    const Vec3& p2 = mesh.vertices[t[2]];
    const double double_area = (p1 - p0).cross(p2 - p0).norm();
    // mesh_repair's test: past it the cotangents grow like longest² / area and would
    // swamp the matrix with rounding.
    if (degenerate_triangle(p0, p1, p2)) continue;
    // Corner k's cotangent, cos/sin = (u·w) / |u x w| with u, w its two edges; every
    // corner's |u x w| is twice the area. It weighs the edge opposite corner k.
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k];
      const std::uint32_t b = t[(k + 1) % 3];
      const std::uint32_t c = t[(k + 2) % 3];
      const Vec3& pa = mesh.vertices[a];
      const double half_cot = 0.5 * (mesh.vertices[b] - pa).dot(mesh.vertices[c] - pa) / double_area;
      triplets.emplace_back(static_cast<Index>(b), static_cast<Index>(c), -half_cot);
      triplets.emplace_back(static_cast<Index>(c), static_cast<Index>(b), -half_cot);
      in_face[a] = true;
    }
  }
  // The diagonal's place; its value is set from the summed off-diagonals below.
  for (std::size_t v = 0; v < in_face.size(); ++v) {
    if (in_face[v]) triplets.emplace_back(static_cast<Index>(v), static_cast<Index>(v), 0.0);
  }

  SparseMatrix laplacian(n, n);
  laplacian.setFromTriplets(triplets.begin(), triplets.end());
  triplets = {};

  // L_ii = -Σ_j L_ij over the summed (and, if asked, clamped) edge weights, so L·1 = 0 to
  // the rounding of one sum. Symmetric: a column's sum is its row's.
  for (Eigen::Index j = 0; j < laplacian.outerSize(); ++j) {
    double* diagonal = nullptr;
    double off_diagonal_sum = 0.0;
    for (SparseMatrix::InnerIterator it(laplacian, j); it; ++it) {
      if (it.row() == j) {
        diagonal = &it.valueRef();
        continue;
      }
      // -w_ij > 0: an edge whose opposite angles sum past 180°.
      if (options.clamp_negative_weights && it.value() > 0.0) it.valueRef() = 0.0;
      off_diagonal_sum += it.value();
    }
    assert(diagonal != nullptr || laplacian.col(j).nonZeros() == 0);
    if (diagonal != nullptr) *diagonal = -off_diagonal_sum;
  }
  return laplacian;
}

}  // namespace probedeform::mesh
