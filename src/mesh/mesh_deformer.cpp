#include "mesh/mesh_deformer.hpp"

#include <numeric>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "util/error.hpp"

namespace probedeform::mesh {

namespace {

constexpr std::size_t kGrainElements = 1024;

}  // namespace

std::vector<ConstraintProbe> constraint_probes(const Rig& rig) {
  std::vector<ConstraintProbe> probes;
  for (const ProbeAtFrame& probe : evaluate_rig(rig, 1.0)) {
    probes.push_back({probe.parameters.centre, probe.constraint_radius});
  }
  return probes;
}

MeshDeformer::MeshDeformer(TriangleMesh rest, const Rig& rig, std::span<const double> vertex_mask,
                           MeshDeformSettings settings)
    : rest_(std::move(rest)), settings_(std::move(settings)), repair_(repair_mesh(rest_)) {
  if (settings_.iterations < 1) throw InputError("--iterations: expected a whole number >= 1");
  if (settings_.vertex_weights.empty()) {
    weights_ = mesh_weights(rest_, repair_, make_mesh_deform_frame(rig, 1.0), vertex_mask);
  } else {
    const std::size_t p = rig.probes.size();
    if (settings_.vertex_weights.size() != rest_.vertices.size() * p) {
      throw std::invalid_argument("MeshDeformer: vertex_weights must hold one weight per vertex and probe");
    }
    weights_.vertices.probe_count = weights_.triangles.probe_count = p;
    weights_.vertices.rotation = settings_.vertex_weights;
    weights_.triangles.rotation.resize(rest_.triangles.size() * p);
    for (std::size_t f = 0; f < rest_.triangles.size(); ++f) {
      for (std::size_t i = 0; i < p; ++i) {
        double sum = 0.0;
        for (const std::uint32_t v : rest_.triangles[f]) sum += settings_.vertex_weights[v * p + i];
        weights_.triangles.rotation[f * p + i] = sum / 3.0;
      }
    }
  }
  if (settings_.arap) {
    solver_.emplace(rest_, ArapSetup{settings_.face_stiffness, constraint_probes(rig), settings_.constraint_weight});
  }
  all_vertices_.resize(rest_.vertices.size());
  std::iota(all_vertices_.begin(), all_vertices_.end(), 0u);
  targets_.resize(rest_.triangles.size());
}

void MeshDeformer::deform_vertices(const DeformFrame& frame, std::span<const std::uint32_t> vertices,
                                   MeshFrame& out) const {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices.size(), kGrainElements),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t k = range.begin(); k != range.end(); ++k) {
                        const std::uint32_t v = vertices[k];
                        const Affine map = blend(frame.blend, frame.probes, weights_.vertices.at(v));
                        out.positions[v] = map.apply(rest_.vertices[v]);
                        out.vertex_linear[v] = map.linear;
                      }
                    });
}

void MeshDeformer::deform(const DeformFrame& frame, MeshFrame& out) { deform(frame, out, settings_.iterations); }

void MeshDeformer::deform(const DeformFrame& frame, MeshFrame& out, int iterations) {
  if (iterations < 1) throw InputError("iterations: expected a whole number >= 1");
  const std::size_t v_count = rest_.vertices.size();
  out.positions.resize(v_count);
  out.vertex_linear.resize(v_count);
  out.energies.clear();
  if (!solver_) {
    deform_vertices(frame, all_vertices_, out);
    return;
  }
  // The targets Â_τ, blended at each triangle, and the probes' own maps A_i.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rest_.triangles.size(), kGrainElements),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t f = range.begin(); f != range.end(); ++f) {
                        targets_[f] = blend(frame.blend, frame.probes, weights_.triangles.at(f)).linear;
                      }
                    });
  probe_maps_.clear();
  for (const BlendProbe& probe : frame.probes) probe_maps_.push_back({probe.linear, probe.offset});
  solver_->solve(targets_, probe_maps_, iterations, out.positions, settings_.report_energies ? &out.energies : nullptr);
  // Vertices outside the solve follow the probes alone.
  deform_vertices(frame, solver_->unsolved_vertices(), out);
  // Elsewhere a vertex's linear map is the area-weighted mean of its triangles' B̂.
  std::vector<double> area(v_count, 0.0);
  for (std::uint32_t v : all_vertices_) {
    if (repair_.welded_index[v] != kNotSolved) out.vertex_linear[v].setZero();
  }
  const auto maps = solver_->face_maps();
  for (std::size_t f = 0; f < rest_.triangles.size(); ++f) {
    const Triangle& t = rest_.triangles[f];
    const double a = area_vector(rest_, t).norm();
    for (std::uint32_t v : t) {
      if (repair_.welded_index[v] == kNotSolved) continue;
      out.vertex_linear[v] += a * maps[f];
      area[v] += a;
    }
  }
  for (std::uint32_t v : all_vertices_) {
    if (repair_.welded_index[v] == kNotSolved) continue;
    if (area[v] > 0.0) {
      out.vertex_linear[v] /= area[v];
    } else {
      out.vertex_linear[v].setIdentity();
    }
  }
}

}  // namespace probedeform::mesh
