#pragma once
// The cotangent Laplacian of a triangle mesh (Pinkall & Polthier 1993; Meyer et al. 2003):
// L_ij = -(cot α_ij + cot β_ij) / 2 for each edge ij (α, β the angles opposite it),
// L_ii = -Σ_j L_ij. Symmetric, L·1 = 0, positive semi-definite on a Delaunay mesh.
#include "mesh/sparse_cholesky.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

struct LaplacianOptions {
  // Negative edge weights (an edge whose opposite angles sum past 180°) become 0. The
  // matrix is then an M-matrix, so a harmonic field stays within its boundary values
  // (the discrete maximum principle); the exact cotangent matrix can overshoot them.
  bool clamp_negative_weights = false;
};

// V x V, both triangles stored. Faces of zero area add nothing (their cotangents are
// undefined); a vertex in no face has an empty row. "Zero area" is mesh_repair's test:
// area below 1e-12 of the longest edge squared, a repeated index or a non-finite corner.
// The clamp acts on each edge's summed weight (both its triangles), and the diagonal is
// minus the (clamped) off-diagonal sum, so L·1 = 0 to one sum's rounding. A clamped
// edge stays stored as an explicit 0.
SparseMatrix cotangent_laplacian(const TriangleMesh& mesh, const LaplacianOptions& options = {});

}  // namespace probedeform::mesh
