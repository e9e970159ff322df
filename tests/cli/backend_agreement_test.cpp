// The two float32 backends against each other and against the double reference: the simd
// kernel (simd/simd_deformer.hpp, every instruction set this machine runs) and the Vulkan
// shader (gpu/gpu_deformer.hpp) are twins of one float maths (shaders/float_maths.h), so
// on the same points they must agree with each other, not only each with the CPU, on
// the rigs where float32 is most delicate: rotations near 0 (the series of Rodrigues' a and
// b) and near π, turns of 720 degrees and more, strong stretches and shears (exp of a
// symmetric matrix far from I), every falloff and normalisation, separate ramps, masks,
// vectors and normals, a cloud far from the world origin and a many-probe rig (both take
// their probe grids). Modes the simd kernel does not blend run the double reference, to
// the bit.
//
// Without a Vulkan device the GPU comparisons are skipped; simd against the CPU still runs.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/gpu_deformer.hpp"
#include "math/blend.hpp"
#include "math/probe.hpp"
#include "simd/simd_deformer.hpp"
#include "support/point_difference.hpp"
#include "support/random_rig.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {
namespace {

using testing::at;
using testing::bounding_box_diagonal;
using testing::longest;
using testing::RandomGeometry;

// Every position within 1e-5 of the rest cloud's bounding-box diagonal of the other
// backend's, every vector and normal within 1e-5 of its attribute's longest input: float32
// rounds at 6e-8 per operation, and the closed forms (sincos of several turns, exp of a
// stretch) amplify it by up to ~50 on these rigs; a wrong coefficient, branch or threshold
// shows at 1e-4 or more.
constexpr double kTolerance = 1e-5;

struct RandomProbe {
  Mat4 rest = Mat4::Identity();
  Mat4 pose = Mat4::Identity();
  std::optional<Vec3> rotation_near;  // the branch of ω, for turns past π
  double radius = 1.0;
  double strength = 1.0;
};

// A probe near [-2, 2]³ whose axes turn by `angle` about a random axis, then change by
// `change` (a stretch or shear, I for none); its centre moves.
RandomProbe turned_probe(RandomGeometry& random, double angle, const Mat3& change) {
  RandomProbe p;
  p.rest = random.frame();
  const Vec3 axis = random.unit_vector();
  const Mat3 turn = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  p.pose = make_affine(turn * change * linear_part(p.rest), translation_part(p.rest) + random.vector(0.5));
  if (std::abs(angle) > 0.9 * std::numbers::pi) p.rotation_near = angle * axis;
  p.radius = random.uniform(0.8, 2.5);
  p.strength = random.uniform(0.5, 1.5);
  return p;
}

DeformFrame make_frame(std::span<const RandomProbe> probes, BlendMode mode, const WeightConfig& weights) {
  DeformFrame frame;
  frame.blend = mode;
  frame.weights = weights;
  for (const RandomProbe& p : probes) {
    const ProbeParameters parameters = parametrise(p.rest, p.pose, p.rotation_near);
    frame.probes.push_back(prepare_blend_probe(mode, parameters, "probe"));
    frame.weight_probes.push_back({parameters.centre, p.radius, p.strength});
  }
  return frame;
}

WeightSettings ramp(Falloff falloff, double power, Normalisation normalisation) {
  WeightSettings s;
  s.falloff = falloff;
  s.power = power;
  s.normalisation = normalisation;
  if (falloff == Falloff::Curve) s.curve = {{0.0, 1.0}, {0.3, 0.8}, {0.9, 0.1}, {1.4, 0.0}};
  return s;
}

WeightConfig one_ramp(const WeightSettings& s) { return {s, s, s, std::nullopt, 1.0}; }

// What one deformation reads, and what it gives.
struct Cloud {
  std::vector<double> rest;                  // 3N
  std::vector<double> mask;                  // N, or empty
  std::vector<std::vector<double>> vectors;  // 3N each
  std::vector<std::vector<double>> normals;  // 3N each
};

struct Deformed {
  std::vector<double> positions;
  std::vector<std::vector<double>> vectors;
  std::vector<std::vector<double>> normals;
};

// n points uniform in offset + [-3, 3]³.
std::vector<double> random_points(RandomGeometry& random, std::size_t n, const Vec3& offset = Vec3::Zero()) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = offset + random.vector(3.0);
    for (int k = 0; k < 3; ++k) xyz[3 * i + static_cast<std::size_t>(k)] = v[k];
  }
  return xyz;
}

// A cloud of n points with, optionally, a mask in [-0.2, 1.2] (clamped by the deformers, with
// exact 0s and 1s), a vector attribute (lengths 0.1 to 3) and a unit-normal attribute.
Cloud make_cloud(RandomGeometry& random, std::size_t n, bool attributes, const Vec3& offset = Vec3::Zero()) {
  Cloud cloud{random_points(random, n, offset), {}, {}, {}};
  if (!attributes) return cloud;
  cloud.mask.resize(n);
  for (std::size_t i = 0; i < n; ++i) cloud.mask[i] = i % 10 == 0 ? double((i / 10) % 2) : random.uniform(-0.2, 1.2);
  std::vector<double> vectors(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = random.uniform(0.1, 3.0) * random.unit_vector();
    for (int k = 0; k < 3; ++k) vectors[3 * i + static_cast<std::size_t>(k)] = v[k];
  }
  cloud.vectors.push_back(std::move(vectors));
  cloud.normals.push_back(random.unit_vectors(n));
  return cloud;
}

// Outputs for `cloud`: positions NaN (a point never written shows), attributes copied (they
// are deformed in place); and the buffers that point at them.
Deformed outputs_for(const Cloud& cloud) {
  return {std::vector<double>(cloud.rest.size(), std::numeric_limits<double>::quiet_NaN()), cloud.vectors,
          cloud.normals};
}

PointBuffers buffers_for(const Cloud& cloud, Deformed& out) {
  PointBuffers buffers{cloud.rest, out.positions, cloud.mask, {}, {}};
  for (auto& v : out.vectors) buffers.vectors.emplace_back(v);
  for (auto& n : out.normals) buffers.normals.emplace_back(n);
  return buffers;
}

// The largest |a_i - b_i| / scale over points i: infinite where either is not finite.
double largest_deviation(std::span<const double> a, std::span<const double> b, double scale) {
  double worst = 0.0;
  for (std::size_t i = 0; 3 * i < b.size(); ++i) {
    const double d = (at(a, i) - at(b, i)).norm() / scale;
    worst = std::isfinite(d) ? std::max(worst, d) : std::numeric_limits<double>::infinity();
  }
  return worst;
}

// The largest deviations seen over the executable, by pair, printed at the end.
struct Largest {
  double simd_gpu = 0.0, simd_cpu = 0.0, gpu_cpu = 0.0;
};

std::ostream& operator<<(std::ostream& out, const Largest& l) {
  return out << "simd-gpu " << l.simd_gpu << ", simd-cpu " << l.simd_cpu << ", gpu-cpu " << l.gpu_cpu;
}

Largest& largest() {
  static Largest seen;
  return seen;
}

Largest& largest_of_test() {  // the running test's
  static Largest seen;
  return seen;
}

// The Vulkan deformer of the whole executable (a pipeline costs 40-200 ms on lavapipe).
std::optional<gpu::Result<gpu::GpuDeformer>>& shared_gpu() {
  static std::optional<gpu::Result<gpu::GpuDeformer>> created;
  return created;
}

// The shared deformer, or nullptr without a device.
gpu::GpuDeformer* gpu_deformer() {
  auto& created = shared_gpu();
  if (!created) created.emplace(gpu::GpuDeformer::create());
  return *created ? &created->value() : nullptr;
}

// Prints the largest deviations, and destroys the deformer before main returns, while the
// Vulkan loader and driver are still loaded (static destructors run in no set order).
class Finish : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!shared_gpu()) return;  // no comparison ran
    std::cout << "[ deviation] largest of the diagonal or attribute length (tolerance " << kTolerance
              << "): " << largest() << (*shared_gpu() ? "" : " (no Vulkan device)") << "\n";
    shared_gpu().reset();
  }
};

[[maybe_unused]] ::testing::Environment* const kFinish = ::testing::AddGlobalTestEnvironment(new Finish);

// Positions, vectors and normals of `a` within kTolerance of `b`; the largest deviation
// kept in `pair` of largest() and largest_of_test().
void expect_agree(const Deformed& a, const Deformed& b, const Cloud& cloud, double Largest::*pair,
                  const std::string& what) {
  double seen = 0.0;
  const double p = largest_deviation(a.positions, b.positions, bounding_box_diagonal(cloud.rest));
  EXPECT_LE(p, kTolerance) << what << ": positions";
  seen = std::max(seen, p);
  for (std::size_t k = 0; k < cloud.vectors.size(); ++k) {
    const double v = largest_deviation(a.vectors[k], b.vectors[k], longest(cloud.vectors[k]));
    EXPECT_LE(v, kTolerance) << what << ": vectors";
    seen = std::max(seen, v);
  }
  for (std::size_t k = 0; k < cloud.normals.size(); ++k) {
    const double n = largest_deviation(a.normals[k], b.normals[k], longest(cloud.normals[k]));
    EXPECT_LE(n, kTolerance) << what << ": normals";
    seen = std::max(seen, n);
  }
  largest().*pair = std::max(largest().*pair, seen);
  largest_of_test().*pair = std::max(largest_of_test().*pair, seen);
}

// Prints the running test's largest deviations, so that a log shows the margins.
class BackendAgreement : public ::testing::Test {
 protected:
  void SetUp() override { largest_of_test() = {}; }
  void TearDown() override { std::cout << "[ deviation] " << largest_of_test() << "\n"; }
};

// One rig and cloud on every backend: the CPU reference, simd on each instruction set, the
// GPU; every pair within kTolerance.
void expect_backends_agree(const DeformFrame& frame, const Cloud& cloud, const std::string& what) {
  Deformed cpu = outputs_for(cloud);
  deform_points(frame, buffers_for(cloud, cpu));
  std::optional<Deformed> gpu;
  if (gpu::GpuDeformer* device = gpu_deformer()) {
    gpu = outputs_for(cloud);
    device->deform_points(frame, buffers_for(cloud, *gpu));
    expect_agree(*gpu, cpu, cloud, &Largest::gpu_cpu, what + ", gpu against cpu");
  }
  for (const simd::Isa isa : simd::detail::supported_isas()) {
    const std::string name = what + ", simd " + std::string(simd::isa_name(isa));
    Deformed out = outputs_for(cloud);
    simd::SimdDeformer(isa).deform_points(frame, buffers_for(cloud, out));
    expect_agree(out, cpu, cloud, &Largest::simd_cpu, name + " against cpu");
    if (gpu) expect_agree(out, *gpu, cloud, &Largest::simd_gpu, name + " against gpu");
  }
}

std::vector<RandomProbe> probes_turned_by(RandomGeometry& random, int count, double lo, double hi,
                                          double stretch_lo = 0.7, double stretch_hi = 1.4) {
  std::vector<RandomProbe> probes;
  for (int i = 0; i < count; ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    probes.push_back(turned_probe(random, sign * random.uniform(lo, hi), random.stretch(stretch_lo, stretch_hi)));
  }
  return probes;
}

// The benchmark's rig (8 probes, inverse weights p = 2, linear), random turns up to 1.5.
TEST_F(BackendAgreement, InverseWeightsOnRandomRigs) {
  RandomGeometry random(2301);
  const WeightConfig weights = one_ramp(ramp(Falloff::Inverse, 2.0, Normalisation::Linear));
  for (int rig = 0; rig < 3; ++rig) {
    const auto probes = probes_turned_by(random, 8, 0.0, 1.5);
    expect_backends_agree(make_frame(probes, BlendMode::Lie, weights), make_cloud(random, 20'000, false),
                          "random rig " + std::to_string(rig));
  }
}

// Turns below θ = 1e-4 blend to an ω̄ whose θ² is below kSmallAngle2 (the series of a and
// b), others just above it: the branch and its coefficients must be the same in both.
TEST_F(BackendAgreement, RotationsNearZero) {
  RandomGeometry random(2302);
  const WeightConfig weights = one_ramp(ramp(Falloff::Cutoff, 2.0, Normalisation::Linear));
  for (const double angle : {1e-6, 5e-5, 1e-4, 3e-4, 1e-3}) {
    const auto probes = probes_turned_by(random, 6, 0.5 * angle, angle, 0.999, 1.001);
    expect_backends_agree(make_frame(probes, BlendMode::Lie, weights), make_cloud(random, 10'000, true),
                          "turns near " + std::to_string(angle));
  }
}

// Turns near π (and past it, on the stated branch): sin θ/2 near 1, cos θ/2 near 0.
TEST_F(BackendAgreement, RotationsNearPi) {
  RandomGeometry random(2303);
  const WeightConfig weights = one_ramp(ramp(Falloff::Inverse, 3.0, Normalisation::Cap));
  for (const double gap : {1e-1, 1e-3, 0.0}) {
    const auto probes = probes_turned_by(random, 6, std::numbers::pi - gap - 1e-3, std::numbers::pi - gap);
    expect_backends_agree(make_frame(probes, BlendMode::Lie, weights), make_cloud(random, 10'000, true),
                          "turns near pi - " + std::to_string(gap));
  }
}

// Turns of 720 degrees and beyond: the range reduction of sin_cos at θ/2 up to ~2.5π.
TEST_F(BackendAgreement, TurnsOfSeveralRevolutions) {
  RandomGeometry random(2304);
  for (const WeightSettings& s :
       {ramp(Falloff::Inverse, 2.0, Normalisation::Linear), ramp(Falloff::Curve, 0.0, Normalisation::None)}) {
    auto probes = probes_turned_by(random, 5, 3.5 * std::numbers::pi, 4.5 * std::numbers::pi);
    probes.push_back(turned_probe(random, 4.0 * std::numbers::pi, Mat3::Identity()));  // exactly 720 degrees
    const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(s));
    ASSERT_GT(frame.probes[0].parameters.omega.norm(), 3.4 * std::numbers::pi);
    expect_backends_agree(frame, make_cloud(random, 10'000, true),
                          "several turns, " + std::string(falloff_name(s.falloff)));
  }
}

// Strong stretches (eigenvalues 0.3 to 3), a near-repeated stretch (the confluent branch of
// exp(Y)) and shears (a linear part that is not symmetric: its polar stretch and turn).
TEST_F(BackendAgreement, ScalesAndShears) {
  RandomGeometry random(2305);
  const WeightConfig weights = one_ramp(ramp(Falloff::Cutoff, 3.0, Normalisation::Softmax));
  {
    const auto probes = probes_turned_by(random, 6, 0.0, 1.0, 0.3, 3.0);
    expect_backends_agree(make_frame(probes, BlendMode::Lie, weights), make_cloud(random, 10'000, true), "scales");
  }
  {
    std::vector<RandomProbe> probes;
    for (int i = 0; i < 6; ++i)
      probes.push_back(turned_probe(random, 0.8, 1.5 * Mat3::Identity() + 1e-4 * random.stretch()));
    expect_backends_agree(make_frame(probes, BlendMode::Lie, weights), make_cloud(random, 10'000, true),
                          "uniform scales");
  }
  {
    std::vector<RandomProbe> probes;
    for (int i = 0; i < 6; ++i) {
      Mat3 shear = Mat3::Identity();
      shear(0, 1) = random.uniform(-0.8, 0.8);
      shear(1, 2) = random.uniform(-0.8, 0.8);
      probes.push_back(turned_probe(random, random.uniform(-1.0, 1.0), shear));
    }
    expect_backends_agree(
        make_frame(probes, BlendMode::Lie, one_ramp(ramp(Falloff::Inverse, 2.0, Normalisation::Linear))),
        make_cloud(random, 10'000, true), "shears");
  }
}

// Every falloff with every normalisation, and separate ramps per component with an envelope.
TEST_F(BackendAgreement, EveryWeightMode) {
  RandomGeometry random(2306);
  using enum Normalisation;
  const auto probes = probes_turned_by(random, 7, 0.0, 2.0);
  // Each falloff meets two normalisations here, the others in the tests above (each pair is
  // a pipeline of its own to compile on the GPU, about a second on lavapipe). Inverse weights
  // go without `none` (unbounded near a centre: exp(Ȳ) overflows). The curve goes without
  // `linear`: a point reached only by the last 0.2% of two probes' tails divides weights of
  // 1e-3 whose float32 inputs alone put 1e-4 into them (the lerp to f = 0 cancels), so both
  // float backends' normals leave the double reference's by 1.1e-5 there, alike.
  const struct {
    Falloff falloff;
    double power;
    Normalisation normalisations[2];
  } cases[] = {{Falloff::Inverse, 1.5, {Softmax, Linear}},
               {Falloff::Cutoff, 2.5, {None, Cap}},
               {Falloff::Curve, 0.0, {Cap, None}}};
  for (const auto& c : cases) {
    for (const Normalisation normalisation : c.normalisations) {
      expect_backends_agree(
          make_frame(probes, BlendMode::Lie, one_ramp(ramp(c.falloff, c.power, normalisation))),
          make_cloud(random, 5'000, true),
          std::string(falloff_name(c.falloff)) + " " + std::string(normalisation_name(normalisation)));
    }
  }
  WeightConfig separate{ramp(Falloff::Inverse, 2.0, Linear), ramp(Falloff::Cutoff, 2.0, Cap),
                        ramp(Falloff::Curve, 0.0, Softmax), std::nullopt, 0.7};
  expect_backends_agree(make_frame(probes, BlendMode::Lie, separate), make_cloud(random, 10'000, true),
                        "separate ramps, envelope 0.7");
}

// A cloud and rig 10^4 from the world origin (both float paths blend relative to a local
// origin), and a rig of 125 probes with bounded reach (the simd and the GPU probe grids).
TEST_F(BackendAgreement, FarFromTheOriginAndManyProbes) {
  RandomGeometry random(2307);
  const Vec3 far(1.0e4, -2.0e4, 5.0e3);
  auto probes = probes_turned_by(random, 6, 0.0, 2.0);
  for (RandomProbe& p : probes) {
    p.rest.topRightCorner<3, 1>() += far;
    p.pose.topRightCorner<3, 1>() += far;
  }
  expect_backends_agree(
      make_frame(probes, BlendMode::Lie, one_ramp(ramp(Falloff::Inverse, 2.0, Normalisation::Linear))),
      make_cloud(random, 10'000, true, far), "far from the origin");

  std::vector<RandomProbe> lattice;
  for (int i = 0; i < 125; ++i) {
    RandomProbe p = turned_probe(random, random.uniform(-2.0, 2.0), random.stretch());
    const Vec3 centre(-3.0 + 1.5 * (i % 5), -3.0 + 1.5 * (i / 5 % 5), -3.0 + 1.5 * (i / 25));
    p.pose.topRightCorner<3, 1>() += centre - translation_part(p.rest);
    p.rest.topRightCorner<3, 1>() = centre;
    p.radius = random.uniform(1.0, 2.0);
    lattice.push_back(p);
  }
  expect_backends_agree(
      make_frame(lattice, BlendMode::Lie, one_ramp(ramp(Falloff::Cutoff, 2.0, Normalisation::Linear))),
      make_cloud(random, 20'000, true), "125 probes");
}

// Modes the kernel does not blend: simd runs the double reference, to the bit (the GPU's
// float twins of those modes are held to the reference by tests/gpu/gpu_deformer_test.cpp).
TEST_F(BackendAgreement, OtherModesTakeTheReference) {
  RandomGeometry random(2308);
  const auto probes = probes_turned_by(random, 6, 0.0, 1.5);
  for (const BlendMode mode : all_blend_modes()) {
    if (simd::SimdDeformer::blends(mode)) continue;
    const DeformFrame frame = make_frame(probes, mode, one_ramp(ramp(Falloff::Inverse, 2.0, Normalisation::Linear)));
    const Cloud cloud = make_cloud(random, 5'000, true);
    Deformed cpu = outputs_for(cloud), out = outputs_for(cloud);
    deform_points(frame, buffers_for(cloud, cpu));
    simd::SimdDeformer().deform_points(frame, buffers_for(cloud, out));
    EXPECT_EQ(out.positions, cpu.positions) << blend_mode_name(mode);
    EXPECT_EQ(out.vectors, cpu.vectors) << blend_mode_name(mode);
    EXPECT_EQ(out.normals, cpu.normals) << blend_mode_name(mode);
  }
}

// The comparison itself can fail: a simd result off by 1e-4 of the diagonal at one point
// (what a wrong coefficient does) is caught.
TEST_F(BackendAgreement, ADeviationAboveTheToleranceFails) {
  RandomGeometry random(2309);
  const Cloud cloud = make_cloud(random, 100, false);
  Deformed a = outputs_for(cloud);
  a.positions = cloud.rest;
  Deformed b = a;
  b.positions[150] += 1e-4 * bounding_box_diagonal(cloud.rest);
  EXPECT_GT(largest_deviation(b.positions, a.positions, bounding_box_diagonal(cloud.rest)), kTolerance);
  EXPECT_EQ(largest_deviation(a.positions, a.positions, 1.0), 0.0);
}

}  // namespace
}  // namespace probedeform
