#pragma once
// The face stiffness α_τ of the mesh deformer (Kaji & Liu 2014, section 5.1; math.md
// "Energy"): painted as an attribute, or learnt from example poses of the mesh.
#include <span>
#include <vector>

#include "math/types.hpp"
#include "mesh/triangle_mesh.hpp"

namespace probedeform::mesh {

// α per triangle from a per-vertex attribute: the mean of its three corners' values.
std::vector<double> stiffness_from_vertices(const TriangleMesh& mesh, std::span<const double> vertex_values);

// The strain of each triangle in a pose of the same mesh: the Hencky strain
// |log σ(F)| (σ the singular values, 2-norm over the three) of the deformation gradient
// F = E' E^-1 of its tetrahedron (ghost vertex at each pose's own normal). 0 for a rigid
// motion or a degenerate triangle.
std::vector<double> face_strain(const TriangleMesh& rest, std::span<const Vec3> pose);

// α learnt from example poses (#V positions each, same triangles): a triangle that
// stretches in the examples is soft. With s_τ its largest strain over the examples and s̄
// the mean of those over all triangles, α_τ = s̄ / (s̄ + s_τ): 1 for a triangle that never
// stretches, 1/2 for one that stretches as much as the average. All 1 if nothing
// stretches. Throws InputError naming the example (by index) with a wrong vertex count.
std::vector<double> learn_stiffness(const TriangleMesh& rest, std::span<const std::vector<Vec3>> examples);

}  // namespace probedeform::mesh
