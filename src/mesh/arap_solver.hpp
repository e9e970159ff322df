#pragma once
// The mesh-based deformer's solve (Kaji & Liu 2014, sections 3.5 and 5; math.md
// "Mesh-based deformer"): the vertex positions whose per-face linear maps B̂_τ come
// closest to the blended targets Â_τ, with the probes' cut-off constraints holding the
// translation.
//
// Each usable triangle τ becomes a tetrahedron with a ghost fourth vertex
// g_τ = centroid + n̂ sqrt(2 area), an extra unknown. With E_τ = [v2-v1, v3-v1, g-v1],
// B̂_τ = E'_τ E_τ^-1 is linear in the unknowns, so the energy
//   Σ_τ α_τ a_τ |Â_τ - B̂_τ|²_F + κ' Σ_i Σ_v d_i(v) |v' - A_i v|²
// has normal equations H X = G, the same H for x, y and z. Each ghost is in one face
// only, so it is eliminated exactly, face by face (a Schur complement), before H is
// formed: H is #V by #V with the sparsity of the mesh's edges. H depends on the rest mesh,
// the stiffness α, κ and the probes' rest centres and constraint radii only: it is
// factored once, and each frame assembles G and back-substitutes three columns.
//
// κ' = κ F / (D L²), with D = Σ_i Σ_v d_i(v) and L the rest mesh's bounding-box
// diagonal: the constraints weigh κ times the faces whatever the mesh's resolution,
// scale and the number of vertices the probes reach.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "math/types.hpp"
#include "mesh/mesh_repair.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

// What H needs of one probe: its rest centre c_i and constraint radius C_i.
struct ConstraintProbe {
  Vec3 centre = Vec3::Zero();
  double radius = 0.5;

  bool operator==(const ConstraintProbe&) const = default;
};

struct ArapSetup {
  std::vector<double> face_stiffness;  // α_τ >= 0 per triangle; empty: every face 1
  std::vector<ConstraintProbe> probes;
  double constraint_weight = 1.0;  // κ
};

// The cut-off weight d(v) = ((|v - c| - C) / C)² inside the constraint radius, else 0.
double constraint_falloff(const ConstraintProbe& probe, const Vec3& v);

class ArapSolver {
 public:
  // Precompute: repairs the mesh for the solve (mesh_repair.hpp), builds H and factors
  // it. Throws InputError if the face stiffness has the wrong length or a negative value.
  ArapSolver(TriangleMesh rest, ArapSetup setup);
  ~ArapSolver();
  ArapSolver(ArapSolver&&) noexcept;
  ArapSolver& operator=(ArapSolver&&) noexcept;

  // Refactors H when the probes' centres, radii or count differ from those it was
  // factored with; true if it did.
  bool update_probes(std::span<const ConstraintProbe> probes);

  // One frame. `face_targets`: Â_τ per triangle of the rest mesh; `probe_maps`: A_i per
  // probe (setup order). `iterations` >= 1: from the second on, a face with no
  // constrained vertex aims at R(B̂_τ) S(Â_τ) (rotation of the last solution, stretch of
  // its target). `deformed` gets every vertex; a vertex in no usable face keeps what the
  // caller put there (see unsolved_vertices()). The energy after each iteration is
  // appended to `energies` if given. Allocates nothing that grows with the factor (the
  // back-end's #V by 3 solution buffer only).
  void solve(std::span<const Mat3> face_targets, std::span<const Affine> probe_maps, int iterations,
             std::span<Vec3> deformed, std::vector<double>* energies = nullptr);

  // B̂_τ per triangle of the last solve (the identity for a face left out of the solve).
  std::span<const Mat3> face_maps() const;
  // Vertices no usable face holds: the caller deforms them vertex by vertex.
  std::span<const std::uint32_t> unsolved_vertices() const;
  // True for each triangle touching a constrained vertex (no refinement there).
  const std::vector<bool>& constrained_faces() const;

  const MeshRepair& repair() const;
  // Anchors added so that nothing drifts: with no vertex within any C_i, each probe's
  // nearest vertex follows it (math.md); a component still unreached gets its vertex
  // nearest a probe (relative to the radius), or holds still with no probes at all.
  std::size_t nearest_vertex_anchors() const;
  std::size_t anchored_components() const;
  std::size_t constraint_count() const;  // (vertex, probe) pairs with d > 0, anchors included
  std::size_t unknowns() const;          // welded vertices (the ghosts are eliminated)
  std::size_t nonzeros() const;          // of H, both triangles
  std::size_t factor_count() const;      // times H was factored (1 + refactors)

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace probedeform::mesh
