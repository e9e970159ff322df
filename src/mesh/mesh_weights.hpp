#pragma once
// Probe weights on a mesh, for every vertex and every triangle, per blend component
// (math.md "Mesh-based deformer", "Harmonic weights"): a distance mode is evaluated at
// the vertex or at the triangle's centroid; harmonic weights come from one Laplace solve
// per probe on the welded mesh, a triangle taking the mean of its three vertices'. The
// mask scales them as on points (a triangle takes its corners' mean mask), then the
// envelope.
//
// They depend on the rest mesh and the probes' rest centres, radii and strengths only,
// so they are computed once per rest mesh, not per frame.
#include <cstddef>
#include <span>
#include <vector>

#include "deform/deform_frame.hpp"
#include "math/blend.hpp"
#include "mesh/harmonic_weights.hpp"
#include "mesh/mesh_repair.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

// Weights of a set of elements (vertices or triangles): element-major, probe_count per
// element, one array per component (stretch and translation empty when the rig's three
// components share one ramp).
struct ElementWeights {
  std::size_t probe_count = 0;
  std::vector<double> rotation, stretch, translation;

  BlendWeights at(std::size_t element) const;
};

struct MeshWeights {
  ElementWeights vertices;         // per input vertex
  ElementWeights triangles;        // per input triangle
  bool harmonic = false;           // some component is harmonic
  HarmonicWeights harmonic_field;  // on the welded mesh, when harmonic
};

// #V by 3 rest positions in `mesh`; `repair` = repair_mesh(mesh); `vertex_mask`: V values
// in [0, 1] (clamped) or empty. Probes as in frame.weight_probes, settings in
// frame.weights.
MeshWeights mesh_weights(const TriangleMesh& mesh, const MeshRepair& repair, const DeformFrame& frame,
                         std::span<const double> vertex_mask);

}  // namespace probedeform::mesh
