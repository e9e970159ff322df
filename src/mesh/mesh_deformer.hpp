#pragma once
// The deformation of one triangle mesh by a rig, frame after frame: vertex by vertex
// (section 3.4, with the mesh's own weights, harmonic included) or by the
// as-rigid-as-possible solve (section 3.5, arap_solver.hpp). Precompute once per rest
// mesh (repair, weights, factor), then deform() per frame.
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "deform/deform_frame.hpp"
#include "mesh/arap_solver.hpp"
#include "mesh/mesh_weights.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

struct MeshDeformSettings {
  bool arap = true;                    // false: vertex by vertex
  int iterations = 1;                  // of the solve, >= 1
  double constraint_weight = 1.0;      // κ
  std::vector<double> face_stiffness;  // α per triangle, or empty (all 1)
  bool report_energies = false;        // fill MeshFrame::energies (one more pass per iteration)
  // Weights given per vertex instead of the rig's: V rows of one weight per probe (rig order),
  // used as they are for every blend component; a triangle takes the mean of its vertices'.
  std::vector<double> vertex_weights;
};

// One frame's result, caller-owned and reused from frame to frame.
struct MeshFrame {
  std::vector<Vec3> positions;      // per vertex
  std::vector<Mat3> vertex_linear;  // per vertex: the linear map vectors and normals follow
  std::vector<double> energies;     // the solve's energy after each iteration (ARAP, if asked)
};

// The constraint probes (rest centre, constraint radius) of a rig.
std::vector<ConstraintProbe> constraint_probes(const Rig& rig);

class MeshDeformer {
 public:
  // `rig` gives the weights' probes and the constraints; `vertex_mask` the rig's mask
  // attribute per vertex, or empty.
  MeshDeformer(TriangleMesh rest, const Rig& rig, std::span<const double> vertex_mask, MeshDeformSettings settings);

  // Deforms the rest mesh with `frame` (made by make_mesh_deform_frame from the same rig).
  void deform(const DeformFrame& frame, MeshFrame& out);
  // The same with `iterations` (>= 1) of the solve instead of the settings'.
  void deform(const DeformFrame& frame, MeshFrame& out, int iterations);

  const TriangleMesh& rest() const { return rest_; }
  const MeshRepair& repair() const { return repair_; }
  const MeshWeights& weights() const { return weights_; }
  // The solver, with --arap; null otherwise.
  const ArapSolver* solver() const { return solver_ ? &*solver_ : nullptr; }

 private:
  void deform_vertices(const DeformFrame& frame, std::span<const std::uint32_t> vertices, MeshFrame& out) const;

  TriangleMesh rest_;
  MeshDeformSettings settings_;
  MeshRepair repair_;
  MeshWeights weights_;
  std::optional<ArapSolver> solver_;
  std::vector<std::uint32_t> all_vertices_;
  std::vector<Mat3> targets_;
  std::vector<Affine> probe_maps_;
};

}  // namespace probedeform::mesh
