#pragma once
// The benchmarks' synthetic scene: seeded random probes and points, the same for every
// benchmark and every run. make_scene draws in the order bench/cpu_deform.cpp does (probes,
// positions, mask, then one unit vector per point for the vector and the normal), so the
// same seed and point count give that program's scene.
#include <cstddef>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "deform/deform_frame.hpp"
#include "math/blend.hpp"
#include "math/probe.hpp"
#include "math/random_geometry.hpp"
#include "math/types.hpp"
#include "weights/point_weights.hpp"

namespace probedeform::bench {

inline constexpr unsigned kSceneSeed = 2014;  // Kaji & Liu

struct Scene {
  std::vector<ProbeParameters> probes;
  std::vector<WeightProbe> weight_probes;
  std::vector<double> rest;     // 3N positions
  std::vector<double> mask;     // N, when made with attributes
  std::vector<double> vectors;  // 3N unit vectors, when made with attributes
  std::vector<double> normals;  // 3N, the same unit vectors
};

// `probes` probes spread over [-2, 2]³, posed by turns of up to 1.5 rad (below π, so that
// every mode, log3, log4 and se3 included, can represent them) and mild stretches; `points`
// points in [-3, 3]³; with `attributes`, a mask in [0, 1] and a unit vector and normal per
// point as well.
inline Scene make_scene(std::size_t points, int probes, bool attributes, unsigned seed = kSceneSeed) {
  RandomGeometry random(seed);
  Scene scene;
  for (int i = 0; i < probes; ++i) {
    const Mat4 rest = make_affine(random.rotation(std::numbers::pi) * random.stretch(0.6, 1.6), random.vector(2.0));
    const Mat3 change = random.rotation(1.5) * random.stretch(0.7, 1.4);
    const Mat4 pose = make_affine(change * linear_part(rest), translation_part(rest) + random.vector(0.5));
    scene.probes.push_back(parametrise(rest, pose));
    scene.weight_probes.push_back({translation_part(rest), random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  scene.rest.resize(3 * points);
  for (double& v : scene.rest) v = random.uniform(-3.0, 3.0);
  if (!attributes) return scene;
  scene.mask.resize(points);
  for (double& m : scene.mask) m = random.uniform(0.0, 1.0);
  scene.vectors.resize(3 * points);
  scene.normals.resize(3 * points);
  for (std::size_t i = 0; i < points; ++i) {
    const Vec3 v = random.unit_vector();
    for (int k = 0; k < 3; ++k) scene.vectors[3 * i + k] = scene.normals[3 * i + k] = v[k];
  }
  return scene;
}

// The scene's probes prepared for `mode`, with the rig's default weights (inverse falloff,
// power 2, linear normalisation).
inline DeformFrame make_frame(const Scene& scene, BlendMode mode) {
  DeformFrame frame;
  frame.blend = mode;
  for (const ProbeParameters& p : scene.probes) {
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
  }
  frame.weight_probes = scene.weight_probes;
  return frame;
}

}  // namespace probedeform::bench
