#pragma once
// Harmonic probe weights on a mesh (Kaji & Liu 2014, section 4.2; math.md "Harmonic
// weights"): for each probe i, the harmonic field with w_i = 1 at the vertex nearest
// probe i and 0 at the vertices nearest every other probe, imposed exactly (Dirichlet).
// One factorisation of the Laplacian's free block serves every probe.
#include <cstddef>
#include <span>
#include <vector>

#include "math/types.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

struct HarmonicWeights {
  std::size_t probe_count = 0;
  // Vertex-major: weights[v * probe_count + i] is probe i's weight at vertex v. Every
  // entry is in [0, 1] and each vertex's entries sum to 1.
  std::vector<double> weights;
  // What had to be decided for an awkward mesh, for the caller's warning.
  std::size_t shared_anchor_vertices = 0;  // a vertex nearest several probes: they share it
  std::size_t unanchored_components = 0;   // components holding no probe's nearest vertex
  std::size_t isolated_vertices = 0;       // in no face: the nearest probe's weight is 1

  std::span<const double> at(std::size_t vertex) const {
    return std::span(weights).subspan(vertex * probe_count, probe_count);
  }
};

// `centres`: the probes' rest positions (#P). Uses the cotangent Laplacian with negative
// weights clamped (cotangent_laplacian.hpp), so the weights are non-negative.
//
// Probe i's anchor is the vertex nearest c_i among those held by a face of non-zero area
// (the first of equals). Solved as L_ff W_f = -L_fc W_c, f the free vertices, c the
// anchors, with one factor of L_ff and #P right-hand sides. An awkward mesh never throws
// or yields NaN:
//  - k probes with the same anchor each get 1/k there (shared_anchor_vertices counts
//    those among the probes' nearest vertices);
//  - a component (of the graph of positive clamped edge weights) holding no anchor gets,
//    for each probe, its own nearest vertex there as an extra anchor, shared alike
//    (unanchored_components);
//  - a vertex in no face of non-zero area takes weight 1 for its nearest probe
//    (isolated_vertices).
// After the solve, negatives (rounding: the exact field is in [0, 1]) become 0 and each
// vertex is divided by its sum. Zero probes: `weights` is empty; one probe: all ones.
// Vertices at the same position are not welded here: pass a welded mesh (mesh_repair.hpp)
// or a seam splits the mesh into components. No dense #V by #V storage; memory is
// O(nnz(L) + #V #P). Throws InputError if a centre is not finite.
HarmonicWeights harmonic_weights(const TriangleMesh& mesh, std::span<const Vec3> centres);

}  // namespace probedeform::mesh
