// The vertex deformer on a Vulkan device (src/gpu/gpu_deformer.hpp) against its reference,
// the CPU path in double (deform/vertex_deformer.hpp): seeded random rigs for every blend
// mode and weight mode, per-component weights, masks, far from the origin, chunking,
// vectors and normals, the motion velocity and the bundled assets; the
// probe grid of many-probe rigs.
//
// One deformer serves the whole executable (pipelines cost 40-200 ms each to create on
// lavapipe). PROBEDEFORM_TEST_VALIDATION=1 creates it with the Khronos validation layer,
// and every test then fails if a validation message appeared while it ran.
#include "gpu/gpu_deformer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/device_list.hpp"
#include "gpu/frame_read.hpp"
#include "gpu/gpu_tuning.hpp"
#include "gpu/probe_grid_buffer.hpp"
#include "io/point_file.hpp"
#include "math/blend.hpp"
#include "math/probe.hpp"
#include "rig/rig.hpp"
#include "support/assets_folder.hpp"
#include "support/exact_values.hpp"
#include "support/point_difference.hpp"
#include "support/random_rig.hpp"
#include "support/scoped_env.hpp"
#include "weights/probe_grid.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {
namespace {

using testing::at;
using testing::bounding_box_diagonal;
using testing::longest;

using testing::first_bit_difference;
using testing::RandomGeometry;

// Parity: the GPU path's largest deviation from the CPU path is at most 1e-5 of
// the rest cloud's bounding-box diagonal. Vectors and normals are measured against their
// attribute's longest input (1 for unit normals).
constexpr double kTolerance = 1e-5;
// float32 rounding alone (about 6e-8 relative per operation) with no blend to amplify it:
// the identity, and one chunking of the same work against another.
constexpr double kRounding = 1e-6;
// Points per chunk of the second deformer: 10'500 points take 11 chunks, the last partial.
constexpr std::size_t kSmallChunk = 1000;

// ---------------------------------------------------------------------------------------
// The shared deformers.

bool validation_requested() {
  const char* value = std::getenv("PROBEDEFORM_TEST_VALIDATION");
  return value != nullptr && std::string_view(value) == "1";
}

struct SharedDeformers {
  std::optional<gpu::Result<gpu::GpuDeformer>> plain;    // GpuOptions' defaults
  std::optional<gpu::Result<gpu::GpuDeformer>> chunked;  // chunk_points = kSmallChunk
  std::optional<gpu::Result<gpu::GpuDeformer>> brute;    // GpuTuning::probe_grid = false
};

SharedDeformers& shared_deformers() {
  static SharedDeformers deformers;
  return deformers;
}

// GpuOptions for `chunk_points` (0: the device's choice), with validation if requested.
gpu::GpuOptions options_with(std::size_t chunk_points) {
  gpu::GpuOptions options;
  options.chunk_points = chunk_points;
  options.validation = validation_requested();
  return options;
}

gpu::Result<gpu::GpuDeformer>& plain_deformer() {
  auto& shared = shared_deformers();
  if (!shared.plain) shared.plain.emplace(gpu::GpuDeformer::create(options_with(0)));
  return *shared.plain;
}

gpu::Result<gpu::GpuDeformer>& chunked_deformer() {
  auto& shared = shared_deformers();
  if (!shared.chunked) shared.chunked.emplace(gpu::GpuDeformer::create(options_with(kSmallChunk)));
  return *shared.chunked;
}

gpu::Result<gpu::GpuDeformer>& brute_force_deformer() {
  auto& shared = shared_deformers();
  if (!shared.brute) {
    gpu::detail::GpuTuning tuning;
    tuning.probe_grid = false;
    shared.brute.emplace(gpu::detail::create_tuned(options_with(0), tuning));
  }
  return *shared.brute;
}

std::size_t validation_messages_so_far() {
  std::size_t messages = 0;
  for (auto* deformer : {&shared_deformers().plain, &shared_deformers().chunked, &shared_deformers().brute}) {
    if (*deformer && **deformer) messages += (*deformer)->value().validation_messages();
  }
  return messages;
}

// The largest position deviation from the CPU (relative to the diagonal) measured by the
// running test against kTolerance; reported by the fixture, so a log shows the margin.
double& largest_parity_deviation() {
  static double largest = 0.0;
  return largest;
}

// Destroys the deformers before main returns, while the Vulkan loader and driver are still
// loaded (static destructors run in no guaranteed order).
class ReleaseDeformers : public ::testing::Environment {
 public:
  void TearDown() override {
    shared_deformers().brute.reset();
    shared_deformers().chunked.reset();
    shared_deformers().plain.reset();
  }
};

[[maybe_unused]] ::testing::Environment* const kReleaseDeformers =
    ::testing::AddGlobalTestEnvironment(new ReleaseDeformers);

class GpuDeformerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto& created = plain_deformer();
    if (!created && validation_requested() && gpu::GpuDeformer::create()) {
      FAIL() << "PROBEDEFORM_TEST_VALIDATION=1, but: " << created.reason();
    }
    if (!created) GTEST_SKIP() << "no Vulkan device: " << created.reason();
    deformer_ = &created.value();
    messages_before_ = validation_messages_so_far();
    largest_parity_deviation() = 0.0;
  }

  void TearDown() override {
    if (deformer_ == nullptr) return;
    EXPECT_EQ(validation_messages_so_far(), messages_before_) << "validation-layer messages while this test ran";
    if (const double largest = largest_parity_deviation(); largest > 0.0) {
      std::ostringstream text;
      text << largest;
      RecordProperty("largest_deviation", text.str());
      std::cout << "[ deviation] largest " << largest << " of the diagonal (tolerance " << kTolerance << ")\n";
    }
  }

  gpu::GpuDeformer& deformer() { return *deformer_; }

  // The deformer of kSmallChunk points per chunk, or nullptr (with a failure) if the
  // device that made the default one cannot make it.
  gpu::GpuDeformer* small_chunk_deformer() {
    auto& created = chunked_deformer();
    if (!created) {
      ADD_FAILURE() << "chunk_points = " << kSmallChunk << ": " << created.reason();
      return nullptr;
    }
    return &created.value();
  }

 private:
  gpu::GpuDeformer* deformer_ = nullptr;
  std::size_t messages_before_ = 0;
};

// ---------------------------------------------------------------------------------------
// Scenes: seeded random probes and points.

// One probe of a random rig: its two frames and how it weighs.
struct RandomProbe {
  Mat4 rest = Mat4::Identity();
  Mat4 pose = Mat4::Identity();
  std::optional<Vec3> rotation_near;  // the branch of ω, for turns past π
  double radius = 1.0;
  double strength = 1.0;
};

// Probes near [-2, 2]³ whose axes turn by at most max_angle (below π, so that the principal
// logs of log3, log4 and se3 represent them), mildly stretched, centres moved.
std::vector<RandomProbe> random_probes(RandomGeometry& random, int count, double max_angle = 1.5) {
  std::vector<RandomProbe> probes;
  for (int i = 0; i < count; ++i) {
    RandomProbe p;
    p.rest = random.frame();
    p.pose = random.pose_of(p.rest, max_angle);
    p.radius = random.uniform(0.5, 2.0);
    p.strength = random.uniform(0.5, 1.5);
    probes.push_back(p);
  }
  return probes;
}

// Probes turned by 1.5 to 2.25 turns either way (720 degrees is in the range), on the
// branch of the stated angle, as a rig's axis and angle give it.
std::vector<RandomProbe> turning_probes(RandomGeometry& random, int count) {
  std::vector<RandomProbe> probes;
  for (int i = 0; i < count; ++i) {
    RandomProbe p;
    p.rest = random.frame();
    const Vec3 axis = random.unit_vector();
    const double sign = random.uniform(-1.0, 1.0) < 0.0 ? -1.0 : 1.0;
    const double angle = sign * random.uniform(3.0, 4.5) * std::numbers::pi;
    const Mat3 change = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * random.stretch();
    p.pose = make_affine(change * linear_part(p.rest), translation_part(p.rest) + random.vector(0.5));
    p.rotation_near = angle * axis;
    p.radius = random.uniform(0.5, 2.0);
    p.strength = random.uniform(0.5, 1.5);
    probes.push_back(p);
  }
  return probes;
}

// The same probes with both frames moved by `offset`.
std::vector<RandomProbe> translated(std::vector<RandomProbe> probes, const Vec3& offset) {
  for (RandomProbe& p : probes) {
    p.rest.topRightCorner<3, 1>() += offset;
    p.pose.topRightCorner<3, 1>() += offset;
  }
  return probes;
}

DeformFrame make_frame(std::span<const RandomProbe> probes, BlendMode mode, const WeightConfig& weights = {}) {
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

// What one deformation reads: positions and, optionally, a mask and attributes.
struct Cloud {
  std::vector<double> rest;                  // 3N
  std::vector<double> mask;                  // N, or empty
  std::vector<std::vector<double>> vectors;  // 3N each
  std::vector<std::vector<double>> normals;  // 3N each
};

void set(std::span<double> xyz, std::size_t i, const Vec3& v) {
  for (int k = 0; k < 3; ++k) xyz[3 * i + k] = v[k];
}

// n points uniform in [-3, 3]³.
std::vector<double> random_points(RandomGeometry& random, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) set(xyz, i, random.vector(3.0));
  return xyz;
}

// n points uniform in [-scale, scale]³.
std::vector<double> random_points_in(RandomGeometry& random, std::size_t n, double scale) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) set(xyz, i, random.vector(scale));
  return xyz;
}

// Vectors of length up to `length`, in random directions.
std::vector<double> random_vectors(RandomGeometry& random, std::size_t n, double length) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    set(xyz, i, random.uniform(0.1, length) * random.unit_vector());
  }
  return xyz;
}

// Mask values in [-0.2, 1.2] (the deformer clamps them to [0, 1]), with exact 0s and 1s.
std::vector<double> random_mask(RandomGeometry& random, std::size_t n) {
  std::vector<double> mask(n);
  for (double& m : mask) m = random.uniform(-0.2, 1.2);
  for (std::size_t i = 0; i < n; i += 10) mask[i] = (i / 10) % 2 == 0 ? 0.0 : 1.0;
  return mask;
}

// ---------------------------------------------------------------------------------------
// Weights.

WeightSettings inverse(double power, Normalisation normalisation) {
  WeightSettings s;
  s.falloff = Falloff::Inverse;
  s.power = power;
  s.normalisation = normalisation;
  return s;
}

WeightSettings cutoff(double power, Normalisation normalisation) {
  WeightSettings s = inverse(power, normalisation);
  s.falloff = Falloff::Cutoff;
  return s;
}

// A drawn curve: flat near the centre, a knee, and a tail past the radius.
WeightSettings curve(Normalisation normalisation) {
  WeightSettings s;
  s.falloff = Falloff::Curve;
  s.normalisation = normalisation;
  s.curve = {{0.0, 1.0}, {0.3, 0.8}, {0.9, 0.1}, {1.4, 0.0}};
  return s;
}

WeightConfig one_ramp(const WeightSettings& settings) { return {settings, settings, settings, std::nullopt, 1.0}; }

// A number as a person writes it: 2, 0.6, 1e+05.
std::string number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

std::string describe(const WeightSettings& s) {
  std::string text(falloff_name(s.falloff));
  if (s.falloff != Falloff::Curve) text += " p=" + number(s.power);
  return text + " " + std::string(normalisation_name(s.normalisation));
}

std::string describe(const DeformFrame& frame) {
  const WeightConfig& w = frame.weights;
  std::string text = std::string(blend_mode_name(frame.blend)) + ", " + describe(w.rotation);
  if (!w.components_equal()) text += " / " + describe(w.stretch) + " / " + describe(w.translation);
  if (w.envelope != 1.0) text += ", envelope " + number(w.envelope);
  return text;
}

// A falloff and the normalisations it is tested with. Inverse weights without
// normalisation grow without bound near a centre (exp(Ȳ) then overflows, in double as in
// float32), so `none` goes with the bounded falloffs only.
struct FalloffCase {
  WeightSettings settings;
  std::vector<Normalisation> normalisations;
};

std::vector<FalloffCase> every_falloff() {
  using enum Normalisation;
  return {
      {inverse(2.0, Linear), {Linear, Softmax, Cap}},
      {inverse(3.0, Linear), {Cap, Linear, Softmax}},
      {cutoff(2.0, Linear), {None, Linear, Cap, Softmax}},
      {curve(Linear), {Softmax, None, Cap, Linear}},
  };
}

// The falloff case's settings with the normalisation for the `index`-th blend mode: over the
// eight modes each falloff meets each of its normalisations at least twice.
WeightSettings settings_for(const FalloffCase& c, std::size_t index) {
  WeightSettings s = c.settings;
  s.normalisation = c.normalisations[index % c.normalisations.size()];
  return s;
}

// ---------------------------------------------------------------------------------------
// Deforming on both sides and comparing.

struct Deformed {
  std::vector<double> positions;
  std::vector<std::vector<double>> vectors;
  std::vector<std::vector<double>> normals;
};

// Output buffers for `cloud`: positions NaN (so that a point never written shows), the
// attributes copied, since they are deformed in place.
Deformed outputs_for(const Cloud& cloud) {
  Deformed out;
  out.positions.assign(cloud.rest.size(), std::numeric_limits<double>::quiet_NaN());
  out.vectors = cloud.vectors;
  out.normals = cloud.normals;
  return out;
}

PointBuffers buffers_for(const Cloud& cloud, Deformed& out) {
  PointBuffers buffers{cloud.rest, out.positions, cloud.mask, {}, {}};
  for (auto& v : out.vectors) buffers.vectors.emplace_back(v);
  for (auto& n : out.normals) buffers.normals.emplace_back(n);
  return buffers;
}

Deformed deform_on_cpu(const DeformFrame& frame, const Cloud& cloud) {
  Deformed out = outputs_for(cloud);
  deform_points(frame, buffers_for(cloud, out));
  return out;
}

Deformed deform_on_gpu(gpu::GpuDeformer& deformer, const DeformFrame& frame, const Cloud& cloud) {
  Deformed out = outputs_for(cloud);
  deformer.deform_points(frame, buffers_for(cloud, out));
  return out;
}

// Two runs that must agree to the bit: positions, vectors and normals.
void expect_same_bits(const Deformed& actual, const Deformed& expected, const std::string& what) {
  EXPECT_EQ(actual.positions, expected.positions) << what;
  EXPECT_EQ(actual.vectors, expected.vectors) << what;
  EXPECT_EQ(actual.normals, expected.normals) << what;
}

// Whether `deformer` runs on a CPU device (VK_PHYSICAL_DEVICE_TYPE_CPU: lavapipe): the
// device list names each device's type, the deformer its device's name.
bool runs_on_cpu_device(const gpu::GpuDeformer& deformer) {
  for (const gpu::DeviceReport& device : gpu::list_devices().devices) {
    if (device.usable && device.name == deformer.device_name()) return device.type == "CPU";
  }
  return false;
}

struct Deviation {
  double value = 0.0;  // the largest |actual - expected| / scale
  std::size_t point = 0;
};

// The largest |actual_i - expected_i| / scale over points i; infinite where either side is
// not finite or the sizes differ.
Deviation largest_deviation(std::span<const double> actual, std::span<const double> expected, double scale) {
  constexpr double kInfinite = std::numeric_limits<double>::infinity();
  if (actual.size() != expected.size()) return {kInfinite, 0};
  Deviation worst;
  for (std::size_t i = 0; 3 * i < expected.size(); ++i) {
    double d = (at(actual, i) - at(expected, i)).norm() / scale;
    if (!std::isfinite(d)) d = kInfinite;
    if (d > worst.value || (d == kInfinite && worst.value != kInfinite)) worst = {d, i};
  }
  return worst;
}

// Expects every position within tolerance · position_scale of `expected`, every vector and
// normal within tolerance · its attribute's longest input.
// Returns the positions' deviation relative to position_scale.
double expect_close(const Deformed& actual, const Deformed& expected, const Cloud& cloud, double position_scale,
                    double tolerance, const std::string& what) {
  const Deviation p = largest_deviation(actual.positions, expected.positions, position_scale);
  if (actual.positions.size() != expected.positions.size()) {
    ADD_FAILURE() << what << ": " << actual.positions.size() << " coordinates, expected " << expected.positions.size();
  } else if (!(p.value <= tolerance)) {
    ADD_FAILURE() << what << ": point " << p.point << " deviates by " << p.value << " of the scale " << position_scale
                  << " (tolerance " << tolerance << "): " << at(actual.positions, p.point).transpose() << " against "
                  << at(expected.positions, p.point).transpose();
  }
  EXPECT_EQ(actual.vectors.size(), expected.vectors.size()) << what;
  EXPECT_EQ(actual.normals.size(), expected.normals.size()) << what;
  for (std::size_t k = 0; k < std::min(actual.vectors.size(), expected.vectors.size()); ++k) {
    const double scale = std::max(longest(cloud.vectors[k]), 1e-300);
    const Deviation v = largest_deviation(actual.vectors[k], expected.vectors[k], scale);
    EXPECT_LE(v.value, tolerance) << what << ": vector attribute " << k << ", point " << v.point;
  }
  for (std::size_t k = 0; k < std::min(actual.normals.size(), expected.normals.size()); ++k) {
    const double scale = std::max(longest(cloud.normals[k]), 1e-300);
    const Deviation n = largest_deviation(actual.normals[k], expected.normals[k], scale);
    EXPECT_LE(n.value, tolerance) << what << ": normal attribute " << k << ", point " << n.point;
  }
  if (tolerance == kTolerance) {
    largest_parity_deviation() = std::max(largest_parity_deviation(), p.value);
  }
  return p.value;
}

// The same work through two pipelines (other specialisation constants: the grid against
// the brute-force loop, texel views against the storage buffer, the loop against
// straight-line passes). Vulkan promises invariance only within one pipeline: a GPU's
// compiler may contract a * b + c into one fma in one pipeline and not in the other (NVIDIA's
// do), or order a sum otherwise, each a float32 rounding (6e-8 relative) that the blend
// carries to the points as another chunking's origin does: so kRounding of the diagonal
// (vectors and normals of their longest input) on such a device. On a CPU device (lavapipe)
// both pipelines compile to the same arithmetic, and the result must agree to the bit.
void expect_same_across_pipelines(const gpu::GpuDeformer& deformer, const Deformed& actual, const Deformed& expected,
                                  const Cloud& cloud, const std::string& what) {
  if (runs_on_cpu_device(deformer)) {
    expect_same_bits(actual, expected, what);
    return;
  }
  expect_close(actual, expected, cloud, bounding_box_diagonal(cloud.rest), kRounding,
               what + " (within rounding: not a CPU device)");
}

// GPU against CPU on one frame, within kTolerance of the cloud's diagonal; returns the
// positions' deviation.
double expect_parity(gpu::GpuDeformer& deformer, const DeformFrame& frame, const Cloud& cloud,
                     const std::string& what) {
  const Deformed expected = deform_on_cpu(frame, cloud);
  const Deformed actual = deform_on_gpu(deformer, frame, cloud);
  return expect_close(actual, expected, cloud, bounding_box_diagonal(cloud.rest), kTolerance, what);
}

// ---------------------------------------------------------------------------------------
// Parity on random rigs.

// The CPU path is the reference: every blend mode with every falloff, and every
// normalisation, agrees with it to kTolerance.
TEST_F(GpuDeformerTest, MatchesCpuForEveryBlendModeAndWeightMode) {
  RandomGeometry random(301);
  const auto falloffs = every_falloff();
  const auto modes = all_blend_modes();
  for (std::size_t m = 0; m < modes.size(); ++m) {
    for (const FalloffCase& falloff : falloffs) {
      const auto probes = random_probes(random, 6);
      const DeformFrame frame = make_frame(probes, modes[m], one_ramp(settings_for(falloff, m)));
      const Cloud cloud{random_points(random, 20'000), {}, {}, {}};
      expect_parity(deformer(), frame, cloud, describe(frame));
    }
  }
}

// Rotations of several turns stay on their stated branch (math.md "Parameters"): lie and
// lie-origin blend ω itself, so the GPU must agree with the CPU past 2π as well.
TEST_F(GpuDeformerTest, MatchesCpuWithRotationsOfSeveralTurns) {
  RandomGeometry random(302);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::LieOrigin}) {
    for (const WeightSettings& settings : {inverse(2.0, Normalisation::Linear), curve(Normalisation::None)}) {
      const auto probes = turning_probes(random, 5);
      const DeformFrame frame = make_frame(probes, mode, one_ramp(settings));
      ASSERT_GT(frame.probes[0].parameters.omega.norm(), 2.9 * std::numbers::pi);
      const Cloud cloud{random_points(random, 20'000), {}, {}, {}};
      expect_parity(deformer(), frame, cloud, describe(frame) + ", several turns");
    }
  }
}

// Probes turned and stretched along their own axes, their spheres' edges crossing the
// cloud: each Y's off-diagonal terms are rounding residues whose products underflow float.
// A CPU device's shader threads flush those denormals (gpu/compute_device.cpp): the result
// is still the CPU's, and the thread that made the device keeps its own floating-point
// behaviour (a denormal product is still one).
TEST_F(GpuDeformerTest, MatchesCpuWithAxisStretchesWhoseResiduesUnderflow) {
  RandomGeometry random(303);
  std::vector<RandomProbe> probes;
  for (int i = 0; i < 8; ++i) {
    RandomProbe p;
    const Vec3 centre = random.vector(2.0);
    const Mat3 turn = Eigen::AngleAxisd(random.uniform(-1.5, 1.5), random.unit_vector()).toRotationMatrix();
    const Vec3 stretch(random.uniform(0.7, 1.3), random.uniform(0.7, 1.3), random.uniform(0.7, 1.3));
    p.rest = make_affine(Mat3::Identity(), centre);
    p.pose = make_affine(turn * stretch.asDiagonal(), centre + random.vector(0.3));
    p.radius = 3.0;
    probes.push_back(p);
  }
  const WeightSettings cutoff{Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(cutoff));
  const Cloud cloud{random_points(random, 20'000), {}, {}, {}};
  expect_parity(deformer(), frame, cloud, describe(frame) + ", axis stretches");

  volatile float tiny = std::numeric_limits<float>::min(), quarter = 0.25f;
  EXPECT_GT(tiny * quarter, 0.0f) << "the calling thread was left flushing denormals";
}

// ω̄, Ȳ and t̄, c̄ each take their own ramp; the mask (clamped to [0, 1]) and an envelope
// below 1 scale every weight: the same on both paths.
TEST_F(GpuDeformerTest, MatchesCpuWithPerComponentWeightsMaskAndEnvelope) {
  RandomGeometry random(303);
  using enum Normalisation;
  const auto modes = all_blend_modes();
  for (std::size_t m = 0; m < modes.size(); ++m) {
    WeightConfig weights;
    if (m % 2 == 0) {
      weights.rotation = inverse(2.0, Linear);
      weights.stretch = cutoff(2.0, Cap);
      weights.translation = curve(Softmax);
    } else {
      weights.rotation = curve(None);
      weights.stretch = inverse(3.0, Softmax);
      weights.translation = cutoff(1.5, Linear);
    }
    weights.envelope = 0.6;
    ASSERT_FALSE(weights.components_equal());
    const auto probes = random_probes(random, 6);
    const DeformFrame frame = make_frame(probes, modes[m], weights);
    const std::size_t n = 10'000;
    Cloud cloud{random_points(random, n), random_mask(random, n), {}, {}};
    expect_parity(deformer(), frame, cloud, describe(frame) + ", masked");
  }
}

// Points and probes 1e5 from the world origin, in every falloff: positions reach float32
// relative to a local origin, so every mode but lie-origin keeps kTolerance there.
// Lie-origin blends about the world origin (docs/math.md: J x plus
// Σ w_i A_i(0)), so any float32 rounding of a weight or of J is multiplied by |x| ≈ 1.7e5:
// asserted near the origin, only recorded far from it.
TEST_F(GpuDeformerTest, MatchesCpuFarFromTheOrigin) {
  RandomGeometry random(304);
  const Vec3 far(1e5, 1e5, 1e5);
  const auto falloffs = every_falloff();
  const auto modes = all_blend_modes();
  for (std::size_t m = 0; m < modes.size(); ++m) {
    for (std::size_t f = 0; f < falloffs.size(); ++f) {
      const auto probes = random_probes(random, 6);
      const WeightConfig weights = one_ramp(settings_for(falloffs[f], m));
      const std::vector<double> near_points = random_points(random, 20'000);
      Cloud far_cloud{near_points, {}, {}, {}};
      for (std::size_t i = 0; 3 * i < near_points.size(); ++i) {
        set(far_cloud.rest, i, at(near_points, i) + far);
      }
      const DeformFrame far_frame = make_frame(translated(probes, far), modes[m], weights);
      const std::string what = describe(far_frame) + ", at (1e5, 1e5, 1e5)";
      if (modes[m] != BlendMode::LieOrigin) {
        expect_parity(deformer(), far_frame, far_cloud, what);
        continue;
      }
      const DeformFrame near_frame = make_frame(probes, modes[m], weights);
      expect_parity(deformer(), near_frame, Cloud{near_points, {}, {}, {}}, describe(near_frame) + ", near the origin");
      const Deformed expected = deform_on_cpu(far_frame, far_cloud);
      const Deformed actual = deform_on_gpu(deformer(), far_frame, far_cloud);
      const double deviation =
          largest_deviation(actual.positions, expected.positions, bounding_box_diagonal(far_cloud.rest)).value;
      RecordProperty("lie_origin_far_deviation_" + std::to_string(f), number(deviation));
      std::cout << "[ recorded ] " << what << ": largest deviation " << deviation
                << " of the diagonal (not asserted: lie-origin blends about the world origin)\n";
    }
  }
}

// Any number of probes (not a compile-time limit): none is the identity on both
// paths, one takes every point, forty overlap everywhere.
TEST_F(GpuDeformerTest, MatchesCpuForAnyProbeCount) {
  RandomGeometry random(305);
  for (const int count : {0, 1, 40}) {
    for (const BlendMode mode : all_blend_modes()) {
      const auto probes = random_probes(random, count);
      const DeformFrame frame = make_frame(probes, mode);
      const Cloud cloud{random_points(random, 5'000), {}, {}, {}};
      expect_parity(deformer(), frame, cloud, describe(frame) + ", " + std::to_string(count) + " probes");
    }
  }
}

// Chunks are an implementation detail: 11 chunks of kSmallChunk points (the last partial),
// with a mask and attributes whose offsets move chunk by chunk, give the one-chunk result
// to float rounding, and the CPU's to kTolerance.
TEST_F(GpuDeformerTest, ChunksGiveTheResultOfOneChunk) {
  gpu::GpuDeformer* small = small_chunk_deformer();
  ASSERT_NE(small, nullptr);
  EXPECT_EQ(small->chunk_points(), kSmallChunk);
  RandomGeometry random(306);
  const std::size_t n = 10'500;
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 5, 1.0);
    const DeformFrame frame = make_frame(probes, mode);
    const Cloud cloud{
        random_points(random, n), random_mask(random, n), {random_vectors(random, n, 2.0)}, {random.unit_vectors(n)}};
    const std::string what = describe(frame);
    small->reset_timings();
    deformer().reset_timings();
    const Deformed chunked = deform_on_gpu(*small, frame, cloud);
    const Deformed whole = deform_on_gpu(deformer(), frame, cloud);
    const Deformed expected = deform_on_cpu(frame, cloud);
    const double diagonal = bounding_box_diagonal(cloud.rest);
    expect_close(chunked, whole, cloud, diagonal, kRounding, what + ", chunked against one chunk");
    expect_close(chunked, expected, cloud, diagonal, kTolerance, what + ", chunked against CPU");
    const std::size_t chunk = small->chunk_points();
    ASSERT_GT(chunk, 0u);
    EXPECT_EQ(small->timings().chunks, (n + chunk - 1) / chunk) << what;
    EXPECT_EQ(small->timings().points, n) << what;
    const std::size_t whole_chunk = deformer().chunk_points();
    ASSERT_GT(whole_chunk, 0u);
    EXPECT_EQ(deformer().timings().chunks, (n + whole_chunk - 1) / whole_chunk) << what;
  }
}

// One point is one chunk of one point; no points is no work and no error.
TEST_F(GpuDeformerTest, OnePointAndNoPoints) {
  RandomGeometry random(307);
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 4);
    const DeformFrame frame = make_frame(probes, mode);
    const Cloud one{random_points(random, 1), {0.5}, {random_vectors(random, 1, 1.0)}, {random.unit_vectors(1)}};
    // A single point has no extent: measure against the extent of the probes and point.
    std::vector<double> extent = one.rest;
    for (const WeightProbe& p : frame.weight_probes) {
      extent.insert(extent.end(), p.centre.data(), p.centre.data() + 3);
    }
    const Deformed expected = deform_on_cpu(frame, one);
    const Deformed actual = deform_on_gpu(deformer(), frame, one);
    expect_close(actual, expected, one, bounding_box_diagonal(extent), kTolerance, describe(frame) + ", one point");

    const Cloud none{{}, {}, {{}}, {{}}};
    deformer().reset_timings();
    Deformed empty = outputs_for(none);
    EXPECT_NO_THROW(deformer().deform_points(frame, buffers_for(none, empty))) << describe(frame);
    EXPECT_EQ(deformer().timings().points, 0u) << describe(frame);
  }
}

// Vectors follow J and normals J^-T, scaled back to their length (math.md "Attributes"),
// two vector attributes and one normal attribute in one pass, as on the CPU. Turns up to
// 1 rad keep linear's J well conditioned, so J^-T does not amplify float32 rounding.
TEST_F(GpuDeformerTest, VectorsAndNormalsMatchCpu) {
  RandomGeometry random(308);
  const std::size_t n = 10'000;
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 6, 1.0);
    const DeformFrame frame = make_frame(probes, mode);
    const Cloud cloud{random_points(random, n),
                      {},
                      {random_vectors(random, n, 1.0), random_vectors(random, n, 50.0)},
                      {random_vectors(random, n, 20.0)}};
    const Deformed expected = deform_on_cpu(frame, cloud);
    const Deformed actual = deform_on_gpu(deformer(), frame, cloud);
    expect_close(actual, expected, cloud, bounding_box_diagonal(cloud.rest), kTolerance, describe(frame));
    ASSERT_EQ(actual.normals.size(), 1u);
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double length = at(cloud.normals[0], i).norm();
      worst = std::max(worst, std::abs(at(actual.normals[0], i).norm() - length) / length);
    }
    EXPECT_LE(worst, kRounding) << describe(frame) << ": normals do not keep their length";
  }
}

// Every probe in its rest pose is the identity in every mode (ψ(I) = 0): positions,
// vectors and normals come back as they went in, bit for bit, with 5 probes (straight-line
// passes) and with 40 (the grid, and the looped passes by brute force), some points beyond
// every probe's reach: doubles that no float holds, -0.0, normals of any length and zero.
// The shader's results equal its float inputs, and the host then takes the input doubles.
TEST_F(GpuDeformerTest, RestPoseIsTheIdentity) {
  auto& brute = brute_force_deformer();
  ASSERT_TRUE(brute) << brute.reason();
  RandomGeometry random(309);
  const std::size_t n = 5'000;
  for (const BlendMode mode : all_blend_modes()) {
    for (const int count : {5, 40}) {
      auto probes = random_probes(random, count);
      for (RandomProbe& p : probes) p.pose = p.rest;
      const DeformFrame frame = make_frame(probes, mode, one_ramp(cutoff(2.0, Normalisation::Linear)));
      const Cloud cloud{testing::exact_test_points(random, n, 3.0),
                        {},
                        {testing::exact_test_vectors(random, n)},
                        {testing::exact_test_normals(random, n)}};
      std::vector<gpu::GpuDeformer*> deformers = {&deformer()};
      if (count == 40) deformers.push_back(&brute.value());  // with 5, the plain one's passes
      for (gpu::GpuDeformer* d : deformers) {
        const Deformed actual = deform_on_gpu(*d, frame, cloud);
        const std::string what =
            describe(frame) + ", " + std::to_string(count) + " probes" + (d == &deformer() ? "" : ", brute force");
        EXPECT_EQ(first_bit_difference(actual.positions, cloud.rest), std::nullopt) << what << ": positions";
        EXPECT_EQ(first_bit_difference(actual.vectors[0], cloud.vectors[0]), std::nullopt) << what << ": vectors";
        EXPECT_EQ(first_bit_difference(actual.normals[0], cloud.normals[0]), std::nullopt) << what << ": normals";
      }
    }
  }
}

// One probe weighs every point alone (inverse weights, linear normalisation), so every mode's
// J is the probe's Â = L(M) L(M0)^-1, turning and stretching: each normal goes to
// (Â^-1)^T n scaled to |n|, to float precision (Eigen's inverse in double, in the test), and a
// zero normal stays zero, bit for bit.
TEST_F(GpuDeformerTest, NormalsKeepTheirLengthUnderATurnAndStretch) {
  RandomGeometry random(313);
  const std::size_t n = 2'000;
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 1);
    const DeformFrame frame = make_frame(probes, mode);
    const Mat3 inverse_transpose =
        (linear_part(probes[0].pose) * linear_part(probes[0].rest).inverse()).inverse().transpose();
    const Cloud cloud{random_points(random, n), {}, {}, {testing::exact_test_normals(random, n)}};
    const Deformed actual = deform_on_gpu(deformer(), frame, cloud);
    double worst_direction = 0.0, worst_length = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 input = at(cloud.normals[0], i);
      if (input.norm() == 0.0) {
        EXPECT_EQ(first_bit_difference(std::span(actual.normals[0]).subspan(3 * i, 3),
                                       std::span(cloud.normals[0]).subspan(3 * i, 3)),
                  std::nullopt)
            << describe(frame) << ", zero normal " << i;
        continue;
      }
      const Vec3 direction = inverse_transpose * input;
      const Vec3 expected = direction * (input.norm() / direction.norm());
      worst_direction = std::max(worst_direction, (at(actual.normals[0], i) - expected).norm() / input.norm());
      worst_length = std::max(worst_length, std::abs(at(actual.normals[0], i).norm() - input.norm()) / input.norm());
    }
    EXPECT_LE(worst_direction, kTolerance) << describe(frame);
    EXPECT_LE(worst_length, kRounding) << describe(frame);
  }
}

// Whatever weight is left belongs to the identity (math.md "Weights"): envelope 0, or a
// mask of 0 at every point, leaves a posed rig's points where they are.
TEST_F(GpuDeformerTest, ZeroWeightIsTheIdentity) {
  RandomGeometry random(310);
  const std::size_t n = 5'000;
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 5);
    DeformFrame frame = make_frame(probes, mode);
    Cloud cloud{random_points(random, n), {}, {random_vectors(random, n, 1.0)}, {random.unit_vectors(n)}};
    const Deformed unchanged{cloud.rest, cloud.vectors, cloud.normals};
    const double diagonal = bounding_box_diagonal(cloud.rest);

    cloud.mask.assign(n, 0.0);
    expect_close(deform_on_gpu(deformer(), frame, cloud), unchanged, cloud, diagonal, kRounding,
                 describe(frame) + ", mask 0");
    cloud.mask.clear();
    frame.weights.envelope = 0.0;
    expect_close(deform_on_gpu(deformer(), frame, cloud), unchanged, cloud, diagonal, kRounding,
                 describe(frame) + ", envelope 0");
  }
}

// A point on probe k's centre takes probe k alone (the inverse falloff's on-centre rule)
// and every mode then reproduces A_k: the point goes to the posed centre T(M_k) = c_k + t_k,
// a vector v to Â_k v and a normal to Â_k^-T n scaled to |n|; no CPU involved.
TEST_F(GpuDeformerTest, PointOnAProbeCentreTakesThatProbe) {
  RandomGeometry random(311);
  const std::size_t n = 2'000;
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 5);
    const DeformFrame frame = make_frame(probes, mode);
    Cloud cloud{random_points(random, n), {}, {random_vectors(random, n, 1.0)}, {random.unit_vectors(n)}};
    Deformed expected = outputs_for(cloud);
    std::vector<std::size_t> on_centre;
    for (std::size_t k = 0; k < probes.size(); ++k) {
      const std::size_t i = 100 + 37 * k;  // not point 0, which may be a chunk's origin
      on_centre.push_back(i);
      set(cloud.rest, i, translation_part(probes[k].rest));
      const Mat3 linear = linear_part(probes[k].pose) * linear_part(probes[k].rest).inverse();
      set(expected.positions, i, translation_part(probes[k].pose));
      set(expected.vectors[0], i, linear * at(cloud.vectors[0], i));
      const Vec3 direction = linear.inverse().transpose() * at(cloud.normals[0], i);
      set(expected.normals[0], i, direction * (at(cloud.normals[0], i).norm() / direction.norm()));
    }
    const Deformed actual = deform_on_gpu(deformer(), frame, cloud);
    const double diagonal = bounding_box_diagonal(cloud.rest);
    for (std::size_t k = 0; k < on_centre.size(); ++k) {
      const std::size_t i = on_centre[k];
      const std::string what = describe(frame) + ", on the centre of probe " + std::to_string(k);
      EXPECT_LE((at(actual.positions, i) - at(expected.positions, i)).norm(), kTolerance * diagonal)
          << what << ": " << at(actual.positions, i).transpose() << " against "
          << at(expected.positions, i).transpose();
      EXPECT_LE((at(actual.vectors[0], i) - at(expected.vectors[0], i)).norm(), kTolerance * longest(cloud.vectors[0]))
          << what << ": vector";
      EXPECT_LE((at(actual.normals[0], i) - at(expected.normals[0], i)).norm(), kTolerance) << what << ": normal";
    }
  }
}

// The motion velocity is (x'(after) - x'(before)) · fps: each deformed position is within
// kTolerance · diagonal of the CPU's, so the velocity is within kTolerance · diagonal · fps
// (the two positions' errors are alike and mostly cancel; this bound is the one that
// follows from the parity contract alone). On both deformers: several chunks and one.
TEST_F(GpuDeformerTest, MotionVelocityMatchesCpu) {
  gpu::GpuDeformer* small = small_chunk_deformer();
  ASSERT_NE(small, nullptr);
  RandomGeometry random(312);
  const std::size_t n = 4'500;
  const double fps = 24.0;
  for (const BlendMode mode : all_blend_modes()) {
    const auto before = random_probes(random, 5);
    auto after = before;
    for (RandomProbe& p : after) {
      p.pose = make_affine(random.rotation(0.1) * linear_part(p.pose), translation_part(p.pose) + random.vector(0.05));
    }
    const DeformFrame frame_before = make_frame(before, mode);
    const DeformFrame frame_after = make_frame(after, mode);
    const std::vector<double> rest = random_points(random, n);
    const std::vector<double> mask = random_mask(random, n);
    const std::vector<double> start = random_vectors(random, n, 1.0);
    std::vector<double> expected = start;
    add_motion_velocity(frame_before, frame_after, fps, rest, mask, expected);
    const double bound = kTolerance * bounding_box_diagonal(rest) * fps;
    for (gpu::GpuDeformer* device : {&deformer(), small}) {
      std::vector<double> velocity = start;
      device->add_motion_velocity(frame_before, frame_after, fps, rest, mask, velocity);
      const Deviation d = largest_deviation(velocity, expected, 1.0);
      EXPECT_LE(d.value, bound) << describe(frame_before) << ", chunk " << device->chunk_points() << ": point "
                                << d.point;
    }
  }
}

// ---------------------------------------------------------------------------------------
// The bundled assets (README "Assets").

struct AssetCase {
  std::string rig;     // in assets/rigs/
  std::string points;  // in assets/
  std::vector<double> frames;
};

// Which point file each rig deforms (README's table). The tentacle's tip is keyed from 0
// to 720 degrees over frames 1-48: halfway and at the end.
const std::vector<AssetCase>& asset_cases() {
  static const std::vector<AssetCase> cases = {
      {"plate_bend.json", "plate.ply", {1.0}},        {"tentacle_swirl.json", "tentacle.ply", {24.0, 48.0}},
      {"particles_six.json", "particles.ply", {1.0}}, {"pillar_twist.json", "pillar.ply", {1.0}},
      {"sphere_squash.json", "sphere.xyz", {1.0}},    {"splats_twist.json", "splats.ply", {1.0}},
  };
  return cases;
}

// The table above names every rig of assets/rigs, so no bundled rig goes untested.
TEST(GpuDeformerAssets, EveryBundledRigHasACase) {
  const std::filesystem::path folder = testing::assets_folder() / "rigs";
  std::set<std::string> listed;
  for (const AssetCase& c : asset_cases()) listed.insert(c.rig);
  std::size_t rigs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() != ".json") continue;
    ++rigs;
    EXPECT_TRUE(listed.contains(entry.path().filename().string())) << entry.path();
  }
  EXPECT_EQ(rigs, listed.size());
}

// The assets with their own rigs, at their own frames, with the attributes they carry
// (velocity `v`, normals): the GPU path agrees with the CPU path to kTolerance.
TEST_F(GpuDeformerTest, BundledAssetsMatchCpu) {
  const std::filesystem::path assets = testing::assets_folder();
  for (const AssetCase& c : asset_cases()) {
    const Rig rig = load_rig(assets / "rigs" / c.rig);
    const auto file = io::load_point_file(assets / c.points);
    Cloud cloud{io::read_vec3(*file, {"x", "y", "z"}), {}, {}, {}};
    if (rig.weights.mask) cloud.mask = file->read_scalar(*rig.weights.mask);
    if (file->has_attribute("vx")) {
      cloud.vectors.push_back(io::read_vec3(*file, {"vx", "vy", "vz"}));
    }
    if (file->has_attribute("nx")) {
      cloud.normals.push_back(io::read_vec3(*file, {"nx", "ny", "nz"}));
    }
    ASSERT_GT(cloud.rest.size(), 0u) << c.points;
    for (const double frame_number : c.frames) {
      const DeformFrame frame = make_deform_frame(rig, frame_number);
      expect_parity(deformer(), frame, cloud, c.rig + " on " + c.points + " at frame " + number(frame_number));
    }
  }
}

// ---------------------------------------------------------------------------------------
// Many probes: the probe grid. Where the weights reach a bounded distance (cutoff;
// a curve ending at 0; no softmax) and the rig has more than the shader's straight-line
// probes, each point visits only the candidates of its grid cell; every other probe has
// weight 0 there, so the result is the brute-force one and must match the CPU's.

// Probes on a jittered lattice of per_axis³ points, `spacing` apart, centred on the origin:
// about `in_reach` of them reach each point inside (radii drawn around the radius whose
// sphere holds that many lattice cells), turns of at most max_angle.
std::vector<RandomProbe> lattice_probes(RandomGeometry& random, int per_axis, double spacing, double in_reach,
                                        double max_angle) {
  const double radius = spacing * std::cbrt(3.0 * in_reach / (4.0 * std::numbers::pi));
  const double half = 0.5 * (per_axis - 1) * spacing;
  std::vector<RandomProbe> probes;
  for (int iz = 0; iz < per_axis; ++iz) {
    for (int iy = 0; iy < per_axis; ++iy) {
      for (int ix = 0; ix < per_axis; ++ix) {
        RandomProbe p;
        const Vec3 at = Vec3(ix, iy, iz) * spacing - Vec3::Constant(half) + random.vector(0.3 * spacing);
        p.rest = make_affine(random.rotation() * random.stretch(0.6, 1.6), at);
        p.pose = random.pose_of(p.rest, max_angle);
        p.radius = radius * random.uniform(0.8, 1.2);
        p.strength = random.uniform(0.5, 1.5);
        probes.push_back(p);
      }
    }
  }
  return probes;
}

// A drawn curve that ends at 0 (so its reach is bounded: 1.2 r) with a flat tail.
WeightSettings bounded_curve(Normalisation normalisation) {
  WeightSettings s = curve(normalisation);
  s.curve = {{0.0, 1.0}, {0.4, 0.7}, {1.0, 0.05}, {1.2, 0.0}, {2.0, 0.0}};
  return s;
}

// The points of `cloud` that no probe of `frame` reaches (every raw weight 0 on the CPU).
std::vector<std::size_t> points_out_of_reach(const DeformFrame& frame, const Cloud& cloud) {
  std::vector<std::size_t> out;
  const double factor = reach_factor(frame.weights).value();
  for (std::size_t i = 0; 3 * i < cloud.rest.size(); ++i) {
    const bool reached = std::any_of(frame.weight_probes.begin(), frame.weight_probes.end(), [&](const WeightProbe& p) {
      return (at(cloud.rest, i) - p.centre).norm() < factor * p.radius;
    });
    if (!reached) out.push_back(i);
  }
  return out;
}

// GPU against CPU, expecting the grid taken on every chunk; returns the deviation.
double expect_grid_parity(gpu::GpuDeformer& deformer, const DeformFrame& frame, const Cloud& cloud,
                          const std::string& what) {
  deformer.reset_timings();
  const double deviation = expect_parity(deformer, frame, cloud, what);
  EXPECT_GT(deformer.timings().chunks, 0u) << what;
  EXPECT_EQ(deformer.timings().grid_chunks, deformer.timings().chunks) << what << ": grid not taken";
  return deviation;
}

// 2197 probes (13³), about 8 reaching each point of the lattice's box, points spread beyond
// it (a fifth of them out of every probe's reach): every blend mode, cutoff and the curve,
// each with linear, cap and no normalisation, agrees with the CPU.
TEST_F(GpuDeformerTest, ProbeGridMatchesCpuForEveryBlendMode) {
  RandomGeometry random(320);
  using enum Normalisation;
  const auto probes = lattice_probes(random, 13, 1.0, 8.0, 0.6);
  const std::vector<WeightSettings> ramps = {cutoff(2.0, Linear),   bounded_curve(Cap), cutoff(1.5, None),
                                             bounded_curve(Linear), cutoff(2.0, Cap),   bounded_curve(None)};
  const auto modes = all_blend_modes();
  for (std::size_t m = 0; m < modes.size(); ++m) {
    const DeformFrame frame = make_frame(probes, modes[m], one_ramp(ramps[m % ramps.size()]));
    ASSERT_GE(frame.probes.size(), 2000u);
    ASSERT_TRUE(gpu::takes_probe_grid(frame)) << describe(frame);
    const Cloud cloud{random_points_in(random, 6'000, 9.0), {}, {}, {}};
    if (m == 0) {
      const std::size_t outside = points_out_of_reach(frame, cloud).size();
      EXPECT_GT(outside, 600u) << "points out of every probe's reach";
      EXPECT_LT(outside, 5'400u) << "points in some probe's reach";
    }
    expect_grid_parity(deformer(), frame, cloud, describe(frame) + ", 2197 probes");
  }
}

// Each slot keeps a grid's lists in its frame buffer from call to call (gpu_deformer.cpp,
// Slot::written_grid) and writes them again where they would be stale: half the spheres
// moved (another grid, other lists), or a frame without the grid wrote records reaching into them (three
// unbounded curves of 16 points: 96 floats past where the lists began). The cloud holds a
// point in each of the grid's first 128 cells, whose starts those records overwrite. Every
// call agrees with the CPU.
TEST_F(GpuDeformerTest, ProbeGridListsKeptFromCallToCallAreNeverStale) {
  RandomGeometry random(327);
  using enum Normalisation;
  const auto probes = lattice_probes(random, 6, 1.0, 8.0, 0.6);
  const DeformFrame grid_frame = make_frame(probes, BlendMode::Lie, one_ramp(cutoff(2.0, Linear)));
  std::vector<RandomProbe> half_moved = probes;  // every other probe moved: other lists
  for (std::size_t i = 0; i < half_moved.size(); i += 2)
    half_moved[i] = translated({half_moved[i]}, Vec3(0.4, -0.3, 0.2))[0];
  const DeformFrame moved = make_frame(half_moved, BlendMode::Lie, one_ramp(cutoff(2.0, Linear)));
  WeightSettings unbounded = curve(Linear);
  unbounded.curve.clear();
  for (int k = 0; k < 16; ++k) unbounded.curve.push_back({0.1 * k, 1.0 - 0.05 * k});  // ends at 0.25
  const DeformFrame no_grid = make_frame(probes, BlendMode::Lie, one_ramp(unbounded));
  ASSERT_TRUE(gpu::takes_probe_grid(grid_frame));
  ASSERT_FALSE(gpu::takes_probe_grid(no_grid));

  Cloud cloud{random_points_in(random, 3'000, 4.0), {}, {}, {}};
  const ProbeGrid grid(grid_frame.weight_probes, reach_factor(grid_frame.weights).value(), kShaderCellPerReach);
  for (std::uint32_t cell = 0; cell < 128; ++cell) {
    const std::uint32_t x = cell % grid.dims()[0], y = cell / grid.dims()[0];
    const Vec3 centre = grid.origin() + grid.cell_size() * Vec3(x + 0.5, y + 0.5, 0.5);
    for (int k = 0; k < 3; ++k) cloud.rest.push_back(centre(k));
  }
  int call = 0;
  const std::vector<const DeformFrame*> calls = {&grid_frame, &grid_frame, &moved, &grid_frame, &no_grid, &grid_frame};
  for (const DeformFrame* frame : calls) {
    const std::string what = describe(*frame) + ", call " + std::to_string(++call);
    if (frame == &no_grid) {
      expect_parity(deformer(), *frame, cloud, what);
    } else {
      expect_grid_parity(deformer(), *frame, cloud, what);
    }
  }
}

// Per-component ramps of different reach (the grid takes the largest), a mask, an envelope,
// vectors and normals, over several chunks (each with its own origin, so its own grid
// origin) and in one.
TEST_F(GpuDeformerTest, ProbeGridMatchesCpuWithComponentsMaskVectorsAndNormals) {
  gpu::GpuDeformer* small = small_chunk_deformer();
  ASSERT_NE(small, nullptr);
  RandomGeometry random(321);
  using enum Normalisation;
  const auto probes = lattice_probes(random, 13, 1.0, 8.0, 0.5);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear, BlendMode::Dq}) {
    WeightConfig weights;
    weights.rotation = cutoff(2.0, Linear);
    weights.stretch = bounded_curve(Cap);
    weights.translation = cutoff(1.5, None);
    weights.envelope = 0.8;
    ASSERT_FALSE(weights.components_equal());
    const DeformFrame frame = make_frame(probes, mode, weights);
    const std::size_t n = 4'500;
    const Cloud cloud{random_points_in(random, n, 9.0),
                      random_mask(random, n),
                      {random_vectors(random, n, 1.0), random_vectors(random, n, 20.0)},
                      {random.unit_vectors(n)}};
    const std::string what = describe(frame) + ", masked, v and N";
    expect_grid_parity(deformer(), frame, cloud, what);
    if (mode == BlendMode::Lie) {  // each deformer compiles its own pipelines: one mode is enough
      expect_grid_parity(*small, frame, cloud, what + ", chunks of " + std::to_string(kSmallChunk));
    }
  }
}

// Far from the world origin the grid's origin goes to each chunk relative to the chunk's
// origin, as the points do: a cloud and rig at (1e5, 1e5, 1e5) find the same cells.
TEST_F(GpuDeformerTest, ProbeGridMatchesCpuFarFromTheOrigin) {
  gpu::GpuDeformer* small = small_chunk_deformer();
  ASSERT_NE(small, nullptr);
  RandomGeometry random(322);
  const Vec3 far(1e5, -1e5, 1e5);
  const auto probes = translated(lattice_probes(random, 13, 1.0, 8.0, 0.6), far);
  const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(cutoff(2.0, Normalisation::Linear)));
  Cloud cloud{random_points_in(random, 4'000, 9.0), {}, {}, {}};
  for (std::size_t i = 0; 3 * i < cloud.rest.size(); ++i) set(cloud.rest, i, at(cloud.rest, i) + far);
  expect_grid_parity(deformer(), frame, cloud, describe(frame) + ", at 1e5");
  expect_grid_parity(*small, frame, cloud, describe(frame) + ", at 1e5, chunked");
}

// The grid only skips probes of weight 0, and adding 0 changes no float: the grid's result
// is the brute-force loop's over every probe (GpuTuning::probe_grid = false) to the bit on
// a CPU device, within rounding elsewhere (another pipeline: expect_same_across_pipelines).
TEST_F(GpuDeformerTest, ProbeGridGivesTheBruteForceLoopsResult) {
  auto& created = brute_force_deformer();
  ASSERT_TRUE(created) << created.reason();
  gpu::GpuDeformer& brute = created.value();
  RandomGeometry random(325);
  const auto probes = lattice_probes(random, 13, 1.0, 8.0, 0.6);
  for (const BlendMode mode : {BlendMode::Lie}) {
    for (const WeightSettings& ramp : {cutoff(2.0, Normalisation::Linear), bounded_curve(Normalisation::None)}) {
      const DeformFrame frame = make_frame(probes, mode, one_ramp(ramp));
      const std::size_t n = 2'000;
      const Cloud cloud{random_points_in(random, n, 9.0),
                        random_mask(random, n),
                        {random_vectors(random, n, 1.0)},
                        {random.unit_vectors(n)}};
      brute.reset_timings();
      const Deformed everything = deform_on_gpu(brute, frame, cloud);
      EXPECT_EQ(brute.timings().grid_chunks, 0u);
      deformer().reset_timings();
      const Deformed grid = deform_on_gpu(deformer(), frame, cloud);
      EXPECT_EQ(deformer().timings().grid_chunks, deformer().timings().chunks);
      const std::string what = describe(frame) + ", grid against every probe";
      expect_same_across_pipelines(deformer(), grid, everything, cloud, what);
    }
  }
}

// The grid's loop reads the records and lists through texel views of the frame buffer
// (kSpecTexelRecords) where they fit the device's maxTexelBufferElements (lavapipe: 128M):
// the same floats as the storage buffer's (GpuTuning::texel_records = false), so the same
// result (expect_same_across_pipelines: to the bit on a CPU device), in modes that read
// records as vec3, vec4 and strided rows.
TEST_F(GpuDeformerTest, ProbeGridReadsTheSameThroughTexelViewsAsThroughTheStorageBuffer) {
  gpu::detail::GpuTuning tuning;
  tuning.texel_records = false;
  gpu::Result<gpu::GpuDeformer> created = gpu::detail::create_tuned(options_with(0), tuning);
  ASSERT_TRUE(created) << created.reason();
  gpu::GpuDeformer& storage = created.value();
  RandomGeometry random(326);
  const auto probes = lattice_probes(random, 13, 1.0, 8.0, 0.6);
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Dq, BlendMode::Log4}) {
    const DeformFrame frame = make_frame(probes, mode, one_ramp(cutoff(2.0, Normalisation::Linear)));
    const std::size_t n = 2'000;
    const Cloud cloud{random_points_in(random, n, 9.0),
                      random_mask(random, n),
                      {random_vectors(random, n, 1.0)},
                      {random.unit_vectors(n)}};
    storage.reset_timings();
    const Deformed read_as_floats = deform_on_gpu(storage, frame, cloud);
    EXPECT_EQ(storage.timings().grid_chunks, storage.timings().chunks);
    EXPECT_EQ(storage.timings().texel_chunks, 0u);
    deformer().reset_timings();
    const Deformed read_as_texels = deform_on_gpu(deformer(), frame, cloud);
    EXPECT_EQ(deformer().timings().texel_chunks, deformer().timings().chunks);
    const std::string what = describe(frame) + ", texel views against the storage buffer";
    expect_same_across_pipelines(deformer(), read_as_texels, read_as_floats, cloud, what);
  }
  EXPECT_EQ(storage.validation_messages(), 0u);
}

// A rig small enough for straight-line passes, visited in the shader's loop instead
// (GpuTuning::straight_line = false, the bench's .../looped rows): the loop visits the same
// probes in the same order and reads the same floats (through the texel views), so the
// result is the same (expect_same_across_pipelines: to the bit on a CPU device), for the
// single pass and for softmax's two passes, with a mask, vectors and normals.
TEST_F(GpuDeformerTest, LoopedPassesGiveTheStraightLinePassesResult) {
  gpu::detail::GpuTuning tuning;
  tuning.straight_line = false;
  gpu::Result<gpu::GpuDeformer> created = gpu::detail::create_tuned(options_with(0), tuning);
  ASSERT_TRUE(created) << created.reason();
  gpu::GpuDeformer& looped = created.value();
  RandomGeometry random(329);
  const auto probes = random_probes(random, 7);
  // Each case compiles two pipelines (about 2 s each on lavapipe with every attribute).
  for (const Normalisation normalisation : {Normalisation::Linear, Normalisation::Softmax}) {
    const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(inverse(2.0, normalisation)));
    const std::size_t n = 2'000;
    const Cloud cloud{
        random_points(random, n), random_mask(random, n), {random_vectors(random, n, 1.0)}, {random.unit_vectors(n)}};
    looped.reset_timings();
    const Deformed in_loop = deform_on_gpu(looped, frame, cloud);
    EXPECT_EQ(looped.timings().texel_chunks, looped.timings().chunks);
    deformer().reset_timings();
    const Deformed straight = deform_on_gpu(deformer(), frame, cloud);
    EXPECT_EQ(deformer().timings().texel_chunks, 0u);
    const std::string what = describe(frame) + ", the loop against straight-line passes";
    expect_same_across_pipelines(deformer(), in_loop, straight, cloud, what);
    EXPECT_NE(in_loop.positions, cloud.rest) << what << ": nothing moved";
  }
  EXPECT_EQ(looped.validation_messages(), 0u);
}

// ---------------------------------------------------------------------------------------
// Where the records are read: the uniform block or the storage buffer (gpu/frame_read.hpp).

// A deformer whose records and curves come from `read` (GpuTuning::frame_read), every
// probe visited in the loop where `brute_force` (GpuTuning::probe_grid = false).
gpu::Result<gpu::GpuDeformer> deformer_reading(gpu::FrameRead read, bool brute_force = false) {
  gpu::detail::GpuTuning tuning;
  tuning.frame_read = read;
  tuning.probe_grid = !brute_force;
  return gpu::detail::create_tuned(options_with(0), tuning);
}

// The uniform block holds the frame buffer's floats at the same places (std140's vec4
// array: float k is component k % 4 of vec4 k / 4), so a frame read from it gives the
// storage buffer's result: to the bit on a CPU device, where both pipelines compile to the
// same arithmetic (expect_same_across_pipelines), and the CPU's within kTolerance. Cases:
// straight-line passes and the loop (40 probes), one pass and softmax's two, records read as
// vec3 (lie), vec4 (dq) and strided rows (log4, linear), the curves (read from the block too)
// per component, with a mask, vectors and normals.
TEST_F(GpuDeformerTest, UniformBlockGivesTheStorageBuffersResult) {
  gpu::Result<gpu::GpuDeformer> uniform_created = deformer_reading(gpu::FrameRead::Uniform);
  gpu::Result<gpu::GpuDeformer> storage_created = deformer_reading(gpu::FrameRead::Storage);
  ASSERT_TRUE(uniform_created) << uniform_created.reason();
  ASSERT_TRUE(storage_created) << storage_created.reason();
  gpu::GpuDeformer& uniform = uniform_created.value();
  gpu::GpuDeformer& storage = storage_created.value();
  RandomGeometry random(331);
  using enum Normalisation;
  WeightConfig per_component;
  per_component.rotation = curve(Linear);
  per_component.stretch = inverse(3.0, Softmax);
  per_component.translation = curve(Cap);
  struct Case {
    int probes;
    BlendMode mode;
    WeightConfig weights;
    bool attributes;  // a mask, a vector and a normal attribute (each case compiles two pipelines, with
                      // every attribute about 2 s each on lavapipe)
  };
  const Case cases[] = {{8, BlendMode::Lie, one_ramp(inverse(2.0, Linear)), true},
                        {8, BlendMode::Dq, per_component, false},
                        {40, BlendMode::Log4, one_ramp(curve(Softmax)), false},
                        {40, BlendMode::Linear, one_ramp(inverse(2.0, Cap)), true}};
  for (const Case& c : cases) {
    const DeformFrame frame = make_frame(random_probes(random, c.probes), c.mode, c.weights);
    const std::size_t n = 2'000;
    Cloud cloud{random_points(random, n), {}, {}, {}};
    if (c.attributes)
      cloud = {cloud.rest, random_mask(random, n), {random_vectors(random, n, 1.0)}, {random.unit_vectors(n)}};
    const std::string what = describe(frame) + ", " + std::to_string(c.probes) + " probes";
    uniform.reset_timings();
    const Deformed from_block = deform_on_gpu(uniform, frame, cloud);
    EXPECT_EQ(uniform.timings().uniform_chunks, uniform.timings().chunks) << what;
    storage.reset_timings();
    const Deformed from_buffer = deform_on_gpu(storage, frame, cloud);
    EXPECT_EQ(storage.timings().uniform_chunks, 0u) << what;
    expect_same_across_pipelines(uniform, from_block, from_buffer, cloud, what + ", uniform block against storage");
    expect_close(from_block, deform_on_cpu(frame, cloud), cloud, bounding_box_diagonal(cloud.rest), kTolerance,
                 what + ", uniform block against the CPU");
    EXPECT_NE(from_block.positions, cloud.rest) << what << ": nothing moved";
  }
  EXPECT_EQ(uniform.validation_messages(), 0u);
  EXPECT_EQ(storage.validation_messages(), 0u);
}

// A frame larger than the uniform block (64 KiB at most: 10,648 records of 128 bytes are
// 1.3 MiB) is read from the storage buffer even where the block is forced, every probe
// visited in the loop (no grid), and matches the CPU. Cutoff weights, so that each point
// sums the few probes in reach, as the CPU does, not 10,648 tiny weights in float32.
TEST_F(GpuDeformerTest, FrameLargerThanTheUniformBlockIsReadFromTheStorageBuffer) {
  gpu::Result<gpu::GpuDeformer> created = deformer_reading(gpu::FrameRead::Uniform, true);
  ASSERT_TRUE(created) << created.reason();
  gpu::GpuDeformer& uniform = created.value();
  RandomGeometry random(332);
  const auto probes = lattice_probes(random, 22, 1.0, 8.0, 0.6);
  ASSERT_EQ(probes.size(), 10'648u);
  const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(cutoff(2.0, Normalisation::Linear)));
  const Cloud cloud{random_points_in(random, 1'000, 10.0), {}, {}, {}};
  uniform.reset_timings();
  const Deformed actual = deform_on_gpu(uniform, frame, cloud);
  EXPECT_GT(uniform.timings().chunks, 0u);
  EXPECT_EQ(uniform.timings().uniform_chunks, 0u);
  EXPECT_EQ(uniform.timings().grid_chunks, 0u);
  expect_close(actual, deform_on_cpu(frame, cloud), cloud, bounding_box_diagonal(cloud.rest), kTolerance,
               describe(frame) + ", 10648 probes, uniform block forced");
  EXPECT_NE(actual.positions, cloud.rest) << "nothing moved";
  EXPECT_EQ(uniform.validation_messages(), 0u);
}

// The default reads the uniform block on a GPU, and on a CPU device in the loop only (40
// probes), not in straight-line passes (4 probes); PROBEDEFORM_GPU_PROBE_RECORDS=uniform or
// =storage forces either for the deformers created while it is set, and any other value is
// refused with a reason naming the variable.
TEST_F(GpuDeformerTest, ProbeRecordsVariableForcesWhereTheRecordsAreRead) {
  RandomGeometry random(333);
  const DeformFrame frame = make_frame(random_probes(random, 4), BlendMode::Lie);
  const DeformFrame looped = make_frame(random_probes(random, 40), BlendMode::Lie);
  const Cloud cloud{random_points(random, 500), {}, {}, {}};
  const auto uniform_share = [&](gpu::GpuDeformer& d, const DeformFrame& f) {
    d.reset_timings();
    deform_on_gpu(d, f, cloud);
    return std::pair{d.timings().uniform_chunks, d.timings().chunks};
  };
  const auto [by_default, chunks] = uniform_share(deformer(), frame);
  EXPECT_EQ(by_default, runs_on_cpu_device(deformer()) ? 0u : chunks) << deformer().device_name();
  const auto [loop_by_default, loop_chunks] = uniform_share(deformer(), looped);
  EXPECT_EQ(loop_by_default, loop_chunks) << deformer().device_name();
  for (const char* value : {"uniform", "storage"}) {
    const testing::ScopedEnv forced("PROBEDEFORM_GPU_PROBE_RECORDS", value);
    gpu::Result<gpu::GpuDeformer> created = gpu::GpuDeformer::create(options_with(0));
    ASSERT_TRUE(created) << value << ": " << created.reason();
    const auto [uniform_chunks, all_chunks] = uniform_share(created.value(), frame);
    EXPECT_EQ(uniform_chunks, std::string_view(value) == "uniform" ? all_chunks : 0u) << value;
  }
  const testing::ScopedEnv bad("PROBEDEFORM_GPU_PROBE_RECORDS", "constant");
  const gpu::Result<gpu::GpuDeformer> refused = gpu::GpuDeformer::create(options_with(0));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.reason().find("PROBEDEFORM_GPU_PROBE_RECORDS=constant"), std::string::npos) << refused.reason();
}

// The staged path's copies back in a command buffer of their own, submitted after a
// semaphore that the dispatch signals (as on a dedicated transfer queue; here on the compute
// queue, GpuTuning::split_copy_out, since lavapipe has one queue family): the same bytes as
// the copies in the dispatch's own command buffer, in 11 chunks three at a time in flight,
// twice over (each slot's semaphore signalled and waited again), with a mask, vectors and
// normals, and two submits a chunk.
TEST_F(GpuDeformerTest, CopiesBackInASubmitOfTheirOwnGiveTheSameBytes) {
  gpu::detail::GpuTuning tuning;
  tuning.force_staging = true;
  gpu::Result<gpu::GpuDeformer> one_created = gpu::detail::create_tuned(options_with(kSmallChunk), tuning);
  tuning.split_copy_out = true;
  gpu::Result<gpu::GpuDeformer> split_created = gpu::detail::create_tuned(options_with(kSmallChunk), tuning);
  ASSERT_TRUE(one_created) << one_created.reason();
  ASSERT_TRUE(split_created) << split_created.reason();
  gpu::GpuDeformer& one = one_created.value();
  gpu::GpuDeformer& split = split_created.value();
  ASSERT_TRUE(one.staged());
  ASSERT_TRUE(split.staged());
  RandomGeometry random(334);
  const DeformFrame frame = make_frame(random_probes(random, 6), BlendMode::Lie);
  const std::size_t n = 10'500;
  const Cloud cloud{
      random_points(random, n), random_mask(random, n), {random_vectors(random, n, 1.0)}, {random.unit_vectors(n)}};
  const Deformed expected = deform_on_gpu(one, frame, cloud);
  EXPECT_NE(expected.positions, cloud.rest) << "nothing moved";
  for (int call = 0; call < 2; ++call) {
    split.reset_timings();
    const Deformed actual = deform_on_gpu(split, frame, cloud);
    EXPECT_EQ(split.timings().chunks, 11u);
    EXPECT_EQ(split.timings().submits, 2 * split.timings().chunks);
    expect_same_bits(actual, expected, "copies back apart, call " + std::to_string(call));
  }
  EXPECT_EQ(one.validation_messages(), 0u);
  EXPECT_EQ(split.validation_messages(), 0u);
}

// With a grid the points go up in grid order and come back to their own places; the chunk
// keeps the origin of memory order, so in one chunk every point gets the same floats as in
// memory order (GpuTuning::grid_order = false): the same result to the bit, with a mask,
// vectors and normals. In several chunks a point may fall in another chunk (another
// origin): there the result is the CPU's within float32, as everywhere.
TEST_F(GpuDeformerTest, ProbeGridGivesTheSameResultInGridOrderAsInMemoryOrder) {
  RandomGeometry random(327);
  const auto probes = lattice_probes(random, 13, 1.0, 8.0, 0.6);
  const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(cutoff(2.0, Normalisation::Linear)));
  const std::size_t n = 3'000;
  const Cloud cloud{random_points_in(random, n, 11.0),
                    random_mask(random, n),
                    {random_vectors(random, n, 1.0)},
                    {random.unit_vectors(n)}};
  gpu::detail::GpuTuning in_memory_order;
  in_memory_order.grid_order = false;
  gpu::Result<gpu::GpuDeformer> memory = gpu::detail::create_tuned(options_with(0), in_memory_order);
  ASSERT_TRUE(memory) << memory.reason();
  const Deformed expected = deform_on_gpu(memory.value(), frame, cloud);
  deformer().reset_timings();
  const Deformed sorted = deform_on_gpu(deformer(), frame, cloud);
  EXPECT_EQ(deformer().timings().grid_chunks, 1u);
  const std::string what = describe(frame) + ", grid order against memory order";
  expect_same_bits(sorted, expected, what);
  EXPECT_NE(sorted.positions, cloud.rest) << what << ": nothing moved";
  EXPECT_EQ(memory.value().validation_messages(), 0u);

  gpu::GpuDeformer* small = small_chunk_deformer();
  ASSERT_NE(small, nullptr);
  expect_grid_parity(*small, frame, cloud, what + ", chunks of " + std::to_string(kSmallChunk));
  EXPECT_EQ(small->timings().chunks, 3u);
}

// A point out of every probe's reach keeps its position bit for bit (every weight 0: the
// identity), as on the CPU; those in reach move.
TEST_F(GpuDeformerTest, ProbeGridLeavesPointsOutOfReachWhereTheyAre) {
  RandomGeometry random(323);
  const auto probes = lattice_probes(random, 13, 1.0, 8.0, 0.6);
  const DeformFrame frame = make_frame(probes, BlendMode::Lie, one_ramp(cutoff(2.0, Normalisation::Linear)));
  const Cloud cloud{random_points_in(random, 3'000, 10.0), {}, {}, {}};
  const std::vector<std::size_t> outside = points_out_of_reach(frame, cloud);
  ASSERT_GT(outside.size(), 100u);
  deformer().reset_timings();
  const Deformed actual = deform_on_gpu(deformer(), frame, cloud);
  EXPECT_EQ(deformer().timings().grid_chunks, deformer().timings().chunks);
  for (const std::size_t i : outside) {
    ASSERT_EQ(at(actual.positions, i), at(cloud.rest, i)) << "point " << i << " out of reach";
  }
  std::size_t moved = 0;
  for (std::size_t i = 0; 3 * i < cloud.rest.size(); ++i) moved += at(actual.positions, i) != at(cloud.rest, i);
  EXPECT_GT(moved, 1'000u);
}

// The grid is taken exactly where it may and pays: bounded reach and more probes than the
// straight-line passes (gpu::kGridMinProbes); not for inverse weights or
// softmax (every probe weighs at every point), a curve that does not end at 0, or a small
// rig. The observable is GpuTimings::grid_chunks.
TEST_F(GpuDeformerTest, ProbeGridIsTakenWhereTheReachIsBoundedAndProbesAreMany) {
  RandomGeometry random(324);
  using enum Normalisation;
  const auto many = lattice_probes(random, 4, 1.0, 8.0, 0.6);  // 64 probes
  const auto few = lattice_probes(random, 3, 1.0, 8.0, 0.6);   // 27 probes
  ASSERT_GE(many.size(), gpu::kGridMinProbes);
  ASSERT_LT(few.size(), gpu::kGridMinProbes);
  WeightSettings open_curve = curve(Linear);
  open_curve.curve = {{0.0, 1.0}, {1.0, 0.1}};  // never 0
  struct Case {
    std::vector<RandomProbe> probes;
    WeightConfig weights;
    bool grid;
    std::string what;
    bool deform = false;  // also deform and compare (each new pipeline costs a compile)
  };
  WeightConfig mixed = one_ramp(cutoff(2.0, Linear));
  mixed.translation = inverse(2.0, Linear);
  const std::vector<Case> cases = {
      {many, one_ramp(cutoff(2.0, Linear)), true, "64 probes, cutoff", true},
      {many, one_ramp(bounded_curve(None)), true, "64 probes, curve ending at 0"},
      {many, one_ramp(inverse(2.0, Linear)), false, "64 probes, inverse", true},
      {many, one_ramp(cutoff(2.0, Softmax)), false, "64 probes, cutoff with softmax"},
      {many, one_ramp(open_curve), false, "64 probes, curve not ending at 0"},
      {many, mixed, false, "64 probes, inverse translation ramp"},
      {few, one_ramp(cutoff(2.0, Linear)), false, "27 probes, cutoff", true},
  };
  for (const Case& c : cases) {
    const DeformFrame frame = make_frame(c.probes, BlendMode::Lie, c.weights);
    EXPECT_EQ(gpu::takes_probe_grid(frame), c.grid) << c.what;
    if (!c.deform) continue;
    const Cloud cloud{random_points_in(random, 2'000, 4.0), {}, {}, {}};
    deformer().reset_timings();
    expect_parity(deformer(), frame, cloud, c.what);
    EXPECT_EQ(deformer().timings().grid_chunks, c.grid ? deformer().timings().chunks : 0u) << c.what;
  }
}

// ---------------------------------------------------------------------------------------
// Timings and validation.

// timings() sums the work since reset_timings(): every point counted once per deform, at
// least one chunk, no phase negative, and some wall time spent.
TEST_F(GpuDeformerTest, TimingsCountTheWork) {
  RandomGeometry random(313);
  const auto probes = random_probes(random, 4);
  const DeformFrame frame = make_frame(probes, BlendMode::Lie);
  const Cloud cloud{random_points(random, 3'000), {}, {}, {}};
  deformer().reset_timings();
  const gpu::GpuTimings& zero = deformer().timings();
  EXPECT_EQ(zero.points, 0u);
  EXPECT_EQ(zero.chunks, 0u);
  EXPECT_EQ(zero.upload + zero.dispatch + zero.download + zero.wall, 0.0);

  deform_on_gpu(deformer(), frame, cloud);
  deform_on_gpu(deformer(), frame, cloud);
  const gpu::GpuTimings& t = deformer().timings();
  EXPECT_EQ(t.points, 6'000u);
  EXPECT_GE(t.chunks, 2u);
  EXPECT_GE(t.upload, 0.0);
  EXPECT_GE(t.dispatch, 0.0);
  EXPECT_GE(t.download, 0.0);
  EXPECT_GT(t.wall, 0.0);
  EXPECT_TRUE(std::isfinite(t.upload + t.dispatch + t.download + t.wall));
}

// Last in the file: no validation-layer message over the whole run.
// Without PROBEDEFORM_TEST_VALIDATION=1 the count is 0 by definition; with it, this test
// deforms in every mode itself, so that it means something when run on its own too.
TEST_F(GpuDeformerTest, NoValidationMessages) {
  RandomGeometry random(314);
  for (const BlendMode mode : all_blend_modes()) {
    const auto probes = random_probes(random, 3);
    const Cloud cloud{random_points(random, 500),
                      random_mask(random, 500),
                      {random_vectors(random, 500, 1.0)},
                      {random.unit_vectors(500)}};
    deform_on_gpu(deformer(), make_frame(probes, mode), cloud);
  }
  std::cout << "[ validation ] " << (validation_requested() ? "requested" : "not requested") << ", device "
            << deformer().device_name() << "\n";
  EXPECT_EQ(validation_messages_so_far(), 0u);
}

}  // namespace
}  // namespace probedeform
