#include "mesh/mesh_weights.hpp"

#include <algorithm>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "weights/point_weights.hpp"

namespace probedeform::mesh {

namespace {

// Elements per TBB task: a few hundred blends of weights each.
constexpr std::size_t kGrainElements = 1024;

// Probe i's harmonic weight at every input vertex: the welded vertex's, or for a vertex
// no usable triangle holds, 1 for the nearest probe.
std::vector<double> harmonic_at_vertices(const TriangleMesh& mesh, const MeshRepair& repair,
                                         const HarmonicWeights& field, std::span<const WeightProbe> probes) {
  const std::size_t m = probes.size();
  std::vector<double> weights(mesh.vertices.size() * m, 0.0);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const std::uint32_t w = repair.welded_index[v];
    if (w != kNotSolved) {
      std::copy_n(field.at(w).begin(), m, weights.begin() + static_cast<std::ptrdiff_t>(v * m));
      continue;
    }
    std::size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < m; ++i) {
      const double d = (mesh.vertices[v] - probes[i].centre).squaredNorm();
      if (d < best) best = d, nearest = i;
    }
    if (m) weights[v * m + nearest] = 1.0;
  }
  return weights;
}

double mask_of(std::span<const double> mask, std::size_t v) {
  return mask.empty() ? 1.0 : std::clamp(mask[v], 0.0, 1.0);
}

// One component's weights for every vertex and every triangle.
void component_weights(const TriangleMesh& mesh, const WeightSettings& settings, const DeformFrame& frame,
                       std::span<const double> harmonic, std::span<const double> mask, std::vector<double>& vertices,
                       std::vector<double>& triangles) {
  const std::size_t m = frame.weight_probes.size();
  const double envelope = frame.weights.envelope;
  vertices.assign(mesh.vertices.size() * m, 0.0);
  triangles.assign(mesh.triangles.size() * m, 0.0);
  const bool is_harmonic = settings.falloff == Falloff::Harmonic;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertices.size(), kGrainElements),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      std::vector<double> distances(m);
                      for (std::size_t v = range.begin(); v != range.end(); ++v) {
                        const std::span<double> out(vertices.data() + v * m, m);
                        const double scale = mask_of(mask, v) * envelope;
                        if (is_harmonic) {
                          for (std::size_t i = 0; i < m; ++i) out[i] = harmonic[v * m + i] * scale;
                        } else {
                          point_weights(settings, frame.weight_probes, mesh.vertices[v], scale, distances, out);
                        }
                      }
                    });
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), kGrainElements),
      [&](const tbb::blocked_range<std::size_t>& range) {
        std::vector<double> distances(m);
        for (std::size_t f = range.begin(); f != range.end(); ++f) {
          const Triangle& t = mesh.triangles[f];
          const std::span<double> out(triangles.data() + f * m, m);
          const double scale = (mask_of(mask, t[0]) + mask_of(mask, t[1]) + mask_of(mask, t[2])) / 3.0 * envelope;
          if (is_harmonic) {
            for (std::size_t i = 0; i < m; ++i) {
              out[i] = (harmonic[t[0] * m + i] + harmonic[t[1] * m + i] + harmonic[t[2] * m + i]) / 3.0 * scale;
            }
          } else {
            point_weights(settings, frame.weight_probes, centroid(mesh, t), scale, distances, out);
          }
        }
      });
}

}  // namespace

BlendWeights ElementWeights::at(std::size_t element) const {
  const auto slice = [&](const std::vector<double>& all) {
    return std::span<const double>(all.data() + element * probe_count, probe_count);
  };
  const std::span<const double> r = slice(rotation);
  if (stretch.empty()) return {r, r, r};
  return {r, slice(stretch), slice(translation)};
}

MeshWeights mesh_weights(const TriangleMesh& mesh, const MeshRepair& repair, const DeformFrame& frame,
                         std::span<const double> vertex_mask) {
  MeshWeights result;
  const WeightConfig& config = frame.weights;
  const std::size_t m = frame.weight_probes.size();
  result.vertices.probe_count = result.triangles.probe_count = m;
  std::vector<double> harmonic;
  for (const WeightSettings* settings : {&config.rotation, &config.stretch, &config.translation}) {
    result.harmonic = result.harmonic || settings->falloff == Falloff::Harmonic;
  }
  if (result.harmonic) {
    std::vector<Vec3> centres;
    for (const WeightProbe& probe : frame.weight_probes) centres.push_back(probe.centre);
    result.harmonic_field = harmonic_weights(repair.welded, centres);
    harmonic = harmonic_at_vertices(mesh, repair, result.harmonic_field, frame.weight_probes);
  }
  component_weights(mesh, config.rotation, frame, harmonic, vertex_mask, result.vertices.rotation,
                    result.triangles.rotation);
  if (!config.components_equal()) {
    component_weights(mesh, config.stretch, frame, harmonic, vertex_mask, result.vertices.stretch,
                      result.triangles.stretch);
    component_weights(mesh, config.translation, frame, harmonic, vertex_mask, result.vertices.translation,
                      result.triangles.translation);
  }
  return result;
}

}  // namespace probedeform::mesh
