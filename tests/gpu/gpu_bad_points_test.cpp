// The Vulkan backend's points that stand alone and its bytes (src/gpu/gpu_deformer.cpp;
// deform/point_isolation.hpp), in chunks of 256 points so that a few hundred points span
// several (lavapipe here: small and quick):
//  - NaN, +Inf, -Inf, 1e308 and -2^61 coordinates and a NaN mask, first, in the middle and
//    last of a chunk and of the call, by the straight-line shader and with the probe grid,
//    deforming and adding velocity: support/bad_points.hpp's checks;
//  - the same bytes in chunks of 256 as in one chunk, and from run to run;
//  - a point the rig deforms to a non-finite position stops the call, naming it and the probe.
// And the shaders' numerics at the edges of float (shaders/scalar.glsl, "No Inf, no NaN"):
// no value in them is meant to be Inf or NaN, since Vulkan 1.1 SPIR-V cannot ask a device's
// compiler to keep them; flags and finite sentinels carry what the infinities did:
//  - bad points through softmax's two passes (whose running maximum started at -inf), in
//    straight-line passes and in the loop;
//  - a softmax whose every logit is so negative that e^w alone underflows float;
//  - a probe whose weight underflows float beside probes in reach;
//  - a stretch whose largest eigenvalue alone leaves float's exp range: reported;
//  - whether each device could have been asked instead (SPIR-V 1.4 with
//    VK_KHR_shader_float_controls' SignedZeroInfNanPreserve): reported, not used.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "deform/non_finite_point.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/gpu_deformer.hpp"
#include "gpu/gpu_tuning.hpp"
#include "gpu/vulkan_instance.hpp"
#include "math/blend.hpp"
#include "math/probe.hpp"
#include "support/bad_points.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {
namespace {

using testing::BadCloud;
using testing::RandomGeometry;

constexpr std::size_t kChunk = 256;
// Parity with the CPU reference, as in gpu_deformer_test.cpp: 1e-5 of the diagonal.
constexpr double kTolerance = 1e-5;
const std::vector<std::size_t> kPlaces = {0, kChunk, kChunk + kChunk / 2 + 1, 2 * kChunk - 1, 3 * kChunk};

// Created once (pipelines take a while on lavapipe), destroyed before the driver unloads.
// `looped`: in chunks too, every rig visited in the shader's loop (no straight-line passes).
struct Deformers {
  std::optional<gpu::Result<gpu::GpuDeformer>> chunked, whole, looped;
};

Deformers& deformers() {
  static Deformers shared;
  return shared;
}

class ReleaseDeformers : public ::testing::Environment {
 public:
  void TearDown() override {
    deformers().looped.reset();
    deformers().chunked.reset();
    deformers().whole.reset();
  }
};

[[maybe_unused]] ::testing::Environment* const kRelease = ::testing::AddGlobalTestEnvironment(new ReleaseDeformers);

class GpuBadPoints : public ::testing::Test {
 protected:
  void SetUp() override {
    Deformers& d = deformers();
    if (!d.chunked) {
      gpu::GpuOptions options;
      options.chunk_points = kChunk;
      d.chunked.emplace(gpu::GpuDeformer::create(options));
      d.whole.emplace(gpu::GpuDeformer::create());
      gpu::detail::GpuTuning tuning;
      tuning.straight_line = false;
      d.looped.emplace(gpu::detail::create_tuned(options, tuning));
    }
    if (!*d.chunked) GTEST_SKIP() << "no Vulkan device: " << d.chunked->reason();
    ASSERT_TRUE(*d.looped) << d.looped->reason();
  }

  static gpu::GpuDeformer& chunked() { return deformers().chunked->value(); }
  static gpu::GpuDeformer& whole() { return deformers().whole->value(); }
  static gpu::GpuDeformer& looped() { return deformers().looped->value(); }

  static testing::DeformCall deform_on(gpu::GpuDeformer& deformer) {
    return [&deformer](const DeformFrame& frame, const PointBuffers& points) {
      (void)deformer.deform_points(frame, points);
    };
  }
  static testing::VelocityCall velocity_on(gpu::GpuDeformer& deformer) {
    return [&deformer](const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                       std::span<const double> mask, std::span<double> velocity) {
      (void)deformer.add_motion_velocity(before, after, fps, rest, mask, velocity);
    };
  }
};

TEST_F(GpuBadPoints, EachPointStandsAlone) {
  RandomGeometry random(11);
  const DeformFrame probes = testing::lie_frame(random, 8);
  // 64 probes, cutoff weights: the shader's probe grid.
  const DeformFrame lattice = testing::lattice_frame(random, 4);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -1.5, 4.5);
  chunked().reset_timings();
  testing::expect_each_point_stands_alone(deform_on(chunked()), probes, cloud, kPlaces, "straight line");
  EXPECT_EQ(chunked().timings().grid_chunks, 0u);
  testing::expect_each_point_stands_alone(deform_on(chunked()), lattice, cloud, kPlaces, "grid");
  EXPECT_GT(chunked().timings().grid_chunks, 0u);
}

TEST_F(GpuBadPoints, EachVelocityStandsAlone) {
  RandomGeometry random(12);
  const DeformFrame probes = testing::lie_frame(random, 8);
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -2.0, 2.0);
  testing::expect_each_velocity_stands_alone(velocity_on(chunked()), probes, testing::moved_frame(probes, random),
                                             cloud, kPlaces, "velocity");
}

// The origin is the rig's, the same for every chunk: 256 points a chunk give one chunk's
// bytes, run after run, and the grid's order of visit changes none.
TEST_F(GpuBadPoints, SameBytesInAnyChunksAndRun) {
  RandomGeometry random(13);
  const BadCloud cloud = testing::random_bad_cloud(random, 10 * kChunk + 3, -1.5, 4.5);
  for (const DeformFrame& frame : {testing::lie_frame(random, 8), testing::lattice_frame(random, 4)}) {
    const testing::BadResult one = testing::deform_cloud(deform_on(whole()), frame, cloud);
    for (int run = 0; run < 2; ++run) {
      const testing::BadResult many = testing::deform_cloud(deform_on(chunked()), frame, cloud);
      EXPECT_EQ(std::memcmp(many.positions.data(), one.positions.data(), one.positions.size() * sizeof(double)), 0);
      EXPECT_EQ(many.vectors, one.vectors);
      EXPECT_EQ(many.normals, one.normals);
    }
  }
}

TEST_F(GpuBadPoints, APointDeformedToNonFiniteIsNamed) {
  RandomGeometry random(14);
  const DeformFrame frame = testing::overflowing_frame(random, 8);
  BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -2.0, 2.0);
  const std::size_t k = kChunk + 5;
  testing::put_at_the_tip(cloud, k);
  try {
    (void)testing::deform_cloud(deform_on(chunked()), frame, cloud);
    ADD_FAILURE() << "no error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()),
              "point " + std::to_string(k) + ": deformed to a non-finite position (probe 'tip')");
  }
  try {
    (void)testing::velocity_of(velocity_on(chunked()), testing::lie_frame(random, 8), frame, cloud);
    ADD_FAILURE() << "no velocity error";
  } catch (const NonFinitePointError& error) {
    EXPECT_EQ(std::string(error.what()),
              "point " + std::to_string(k) + ": deformed to a non-finite velocity (probe 'tip')");
  }
}

// ---------------------------------------------------------------------------------------
// Numerics at the edges of float.

testing::DeformCall on_cpu() {
  return [](const DeformFrame& frame, const PointBuffers& points) { deform_points(frame, points); };
}

void use_everywhere(DeformFrame& frame, const WeightSettings& settings) {
  frame.weights.rotation = frame.weights.stretch = frame.weights.translation = settings;
}

WeightSettings settings(Falloff falloff, Normalisation normalisation) {
  WeightSettings s;
  s.falloff = falloff;
  s.normalisation = normalisation;
  return s;
}

double diagonal_of(const std::vector<double>& xyz) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; 3 * i < xyz.size(); ++i) {
    const Vec3 x(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  return (hi - lo).norm();
}

// The largest distance of a deformed position from the CPU's, over the diagonal.
double largest_deviation(const testing::BadResult& actual, const testing::BadResult& expected,
                         const std::vector<double>& rest) {
  double largest = 0.0;
  for (std::size_t k = 0; k < expected.positions.size(); ++k) {
    const double d = std::abs(actual.positions[k] - expected.positions[k]);
    largest = std::isfinite(d) ? std::max(largest, d) : std::numeric_limits<double>::infinity();
  }
  return largest / diagonal_of(rest);
}

// How many points the deformation moved at all.
std::size_t moved_points(const testing::BadResult& result, const BadCloud& cloud) {
  std::size_t moved = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) moved += !testing::same_bits(result.positions, i, cloud.rest, i);
  return moved;
}

// Softmax takes two passes over the probes, the first keeping a running maximum of the
// weights that used to start at -inf: a NaN, an infinite, a far coordinate and a NaN mask
// still leave the point as it was (the double reference's, far) and every other point's bits
// alone, in straight-line passes and in the loop.
TEST_F(GpuBadPoints, NonFinitePointsStandAloneThroughSoftmaxsTwoPasses) {
  RandomGeometry random(41);
  DeformFrame frame = testing::lie_frame(random, 6);
  use_everywhere(frame, settings(Falloff::Inverse, Normalisation::Softmax));
  const BadCloud cloud = testing::random_bad_cloud(random, 3 * kChunk, -1.5, 4.5);
  chunked().reset_timings();
  testing::expect_each_point_stands_alone(deform_on(chunked()), frame, cloud, kPlaces, "softmax, straight line");
  EXPECT_EQ(chunked().timings().texel_chunks, 0u);  // the straight-line passes read no texels
  looped().reset_timings();
  testing::expect_each_point_stands_alone(deform_on(looped()), frame, cloud, kPlaces, "softmax, loop");
  EXPECT_EQ(looped().timings().texel_chunks, looped().timings().chunks);
}

// Logits of -150 to -400 at every point (cutoff weights of negative strength, radius 20):
// e^w underflows float for each (e^-88 is below its smallest normal), so a softmax that did
// not take the maximum out first would divide 0 by 0. With it, the result is the CPU's.
TEST_F(GpuBadPoints, SoftmaxOfVeryNegativeLogitsMatchesCpu) {
  RandomGeometry random(42);
  DeformFrame frame = testing::lie_frame(random, 6);
  use_everywhere(frame, settings(Falloff::Cutoff, Normalisation::Softmax));
  for (WeightProbe& probe : frame.weight_probes) {
    probe.radius = 20.0;
    probe.strength = -random.uniform(300.0, 400.0);
  }
  const BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -2.0, 2.0);
  // Every logit s (1 - d/r)² of every point below -88.
  double largest_logit = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3 x(cloud.rest[3 * i], cloud.rest[3 * i + 1], cloud.rest[3 * i + 2]);
    for (const WeightProbe& probe : frame.weight_probes) {
      const double u = 1.0 - (x - probe.centre).norm() / probe.radius;
      largest_logit = std::max(largest_logit, probe.strength * u * u);
    }
  }
  ASSERT_LT(largest_logit, -88.0);
  const testing::BadResult expected = testing::deform_cloud(on_cpu(), frame, cloud);
  ASSERT_GT(moved_points(expected, cloud), cloud.size() / 2);
  for (gpu::GpuDeformer* deformer : {&chunked(), &looped()}) {
    const testing::BadResult actual = testing::deform_cloud(deform_on(*deformer), frame, cloud);
    EXPECT_LE(largest_deviation(actual, expected, cloud.rest), kTolerance)
        << (deformer == &chunked() ? "straight line" : "loop");
  }
}

// Probes in reach and one of strength 1e-36 at (12, 12, 12): its inverse weight s r / d²
// (d² >= 300 from the points) is below float's smallest normal (0 where denormals are
// flushed, as on lavapipe) while the double reference keeps it. Beside the others it is
// negligible there too, so linear and softmax normalisation give the CPU's result.
TEST_F(GpuBadPoints, AProbesUnderflowingWeightLeavesTheOthersNormalisation) {
  RandomGeometry random(43);
  for (const Normalisation normalisation : {Normalisation::Linear, Normalisation::Softmax}) {
    DeformFrame frame = testing::lie_frame(random, 5);
    use_everywhere(frame, settings(Falloff::Inverse, normalisation));
    ProbeParameters faint;
    faint.centre = Vec3(12.0, 12.0, 12.0);
    faint.omega = Vec3(0.3, 0.2, 0.1);
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, faint, "faint"));
    frame.weight_probes.push_back({faint.centre, 1.0, 1e-36});
    frame.probe_names.push_back("faint");
    const BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, -2.0, 2.0);
    const double faint_weight = 1e-36 / (faint.centre - Vec3::Constant(2.0)).squaredNorm();  // the largest
    ASSERT_LT(faint_weight, static_cast<double>(std::numeric_limits<float>::min()));
    const testing::BadResult expected = testing::deform_cloud(on_cpu(), frame, cloud);
    ASSERT_GT(moved_points(expected, cloud), cloud.size() / 2);
    const std::string what(normalisation_name(normalisation));
    for (gpu::GpuDeformer* deformer : {&chunked(), &looped()}) {
      const testing::BadResult actual = testing::deform_cloud(deform_on(*deformer), frame, cloud);
      EXPECT_LE(largest_deviation(actual, expected, cloud.rest), kTolerance)
          << what << (deformer == &chunked() ? ", straight line" : ", loop");
    }
  }
}

// One probe at the world origin (so the float origin too) whose stretch has one large
// eigenvalue: log stretch diag(1, 0, 0) at a cutoff weight λ1 at the point (0.1, 0.1, 0.1),
// so J = diag(e^λ1, 1, 1) and c̄ = 0. e^λ1 comes from e^λ2 = 1 and expm1 of the gap. At
// λ1 = 428 it is far beyond float; at 88.42 it is 2.5e38, within a factor 1.42 of FLT_MAX,
// where the exp's 2^k is 2^128 and always counted as beyond (it was +inf): there J x is
// 2.5e37, finite, so only the shader's flag, not an infinity in the arithmetic, can report
// it. Either way the point is reported as deformed to a non-finite position (in double the
// blend is finite: a float backend's overflow), and the points out of reach are not.
TEST_F(GpuBadPoints, AStretchBeyondFloatsExpIsReportedAsNonFinite) {
  RandomGeometry random(44);
  BadCloud cloud = testing::random_bad_cloud(random, 2 * kChunk, 2.0, 4.0);  // out of reach
  const std::size_t k = kChunk + 3;
  const Vec3 x(0.1, 0.1, 0.1);
  for (const double eigenvalue : {428.0, 88.42}) {
    DeformFrame frame;
    use_everywhere(frame, settings(Falloff::Cutoff, Normalisation::None));
    ProbeParameters p;
    p.log_stretch = Vec3(1.0, 0.0, 0.0).asDiagonal();
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "tip"));
    const double u = 1.0 - x.norm();
    frame.weight_probes.push_back({p.centre, 1.0, eigenvalue / (u * u)});
    frame.probe_names.push_back("tip");
    const std::string what = "λ1 = " + std::to_string(eigenvalue);
    for (gpu::GpuDeformer* deformer : {&chunked(), &looped()}) {
      const std::string where = what + (deformer == &chunked() ? ", straight line" : ", loop");
      const testing::BadResult without = testing::deform_cloud(deform_on(*deformer), frame, cloud);
      EXPECT_EQ(moved_points(without, cloud), 0u) << where;
      BadCloud with = cloud;
      for (int a = 0; a < 3; ++a) with.rest[3 * k + a] = x[a];
      with.mask[k] = 1.0;
      try {
        (void)testing::deform_cloud(deform_on(*deformer), frame, with);
        ADD_FAILURE() << where << ": no error";
      } catch (const NonFinitePointError& error) {
        EXPECT_EQ(error.point(), k) << where;
        EXPECT_EQ(error.result(), "position") << where;
      }
    }
  }
}

// What a device offers toward float controls (VK_KHR_shader_float_controls, core in 1.2).
struct FloatControls {
  bool float_controls = false;    // the extension
  bool spirv_1_4 = false;         // VK_KHR_spirv_1_4: SPIR-V 1.4 on our Vulkan 1.1 instance
  bool preserve_float32 = false;  // shaderSignedZeroInfNanPreserveFloat32
};

FloatControls float_controls_of(VkPhysicalDevice device) {
  std::uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data());
  FloatControls controls;
  for (const VkExtensionProperties& e : extensions) {
    controls.float_controls =
        controls.float_controls || std::strcmp(e.extensionName, "VK_KHR_shader_float_controls") == 0;
    controls.spirv_1_4 = controls.spirv_1_4 || std::strcmp(e.extensionName, "VK_KHR_spirv_1_4") == 0;
  }
  if (controls.float_controls) {
    VkPhysicalDeviceFloatControlsPropertiesKHR properties{};
    properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FLOAT_CONTROLS_PROPERTIES_KHR;
    VkPhysicalDeviceProperties2 all{};
    all.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    all.pNext = &properties;
    vkGetPhysicalDeviceProperties2(device, &all);
    controls.preserve_float32 = properties.shaderSignedZeroInfNanPreserveFloat32 == VK_TRUE;
  }
  return controls;
}

// Whether the shaders could declare SignedZeroInfNanPreserve instead of doing without Inf
// and NaN: it takes SPIR-V 1.4 (VK_KHR_spirv_1_4, which requires
// VK_KHR_shader_float_controls, on the backend's Vulkan 1.1 instance) and the device's
// shaderSignedZeroInfNanPreserveFloat32. Said per device, and as a test property; the
// shaders do not depend on it. What Vulkan requires of the driver is checked.
TEST(GpuFloatControls, SaysWhetherSpirv14CouldPreserveInfAndNan) {
  gpu::Result<gpu::VulkanInstance> instance = gpu::VulkanInstance::create(false);
  if (!instance) GTEST_SKIP() << "no Vulkan instance: " << instance.reason();
  std::uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance.value().handle(), &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(instance.value().handle(), &count, devices.data());
  if (devices.empty()) GTEST_SKIP() << "no Vulkan device";
  std::string summary;
  for (VkPhysicalDevice device : devices) {
    VkPhysicalDeviceProperties properties{};
    vkGetPhysicalDeviceProperties(device, &properties);
    const FloatControls controls = float_controls_of(device);
    // VK_KHR_spirv_1_4 requires VK_KHR_shader_float_controls (its extension dependency).
    if (controls.spirv_1_4) {
      EXPECT_TRUE(controls.float_controls) << properties.deviceName;
    }
    const bool available = controls.spirv_1_4 && controls.float_controls && controls.preserve_float32;
    std::string line = std::string(properties.deviceName) + ": SPIR-V 1.4 with SignedZeroInfNanPreserve ";
    line += available ? "available" : "not available";
    line += std::string(" (VK_KHR_shader_float_controls ") + (controls.float_controls ? "yes" : "no") +
            ", VK_KHR_spirv_1_4 " + (controls.spirv_1_4 ? "yes" : "no") + ", shaderSignedZeroInfNanPreserveFloat32 " +
            (controls.preserve_float32 ? "yes" : "no") + ")";
    std::cout << "[ float controls] " << line << "\n";
    summary += (summary.empty() ? "" : "; ") + line;
  }
  RecordProperty("float_controls", summary);
}

}  // namespace
}  // namespace probedeform
