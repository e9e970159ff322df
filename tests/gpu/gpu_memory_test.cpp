// Where the GPU deformer keeps its buffers (src/gpu/gpu_deformer.hpp, "Memory by role"):
// the device-local buffers and staging copies a discrete GPU takes, forced on a device whose
// memory is the host's (lavapipe), give the zero-copy path's bits and the CPU reference's
// result; a buffer that finds no device memory goes to host memory, said once; a sequence
// of frames over one input sends its rest positions once; a frame of one chunk is one
// submit, with its descriptors written once for the buffers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/gpu_deformer.hpp"
#include "gpu/gpu_tuning.hpp"
#include "math/probe.hpp"
#include "support/bad_points.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::BadCloud;
using testing::RandomGeometry;

// The GPU's parity with the CPU reference: 1e-5 of the cloud's diagonal (gpu_deformer_test).
constexpr double kTolerance = 1e-5;
// 10,500 points in chunks of 1000: eleven chunks through the three slots, the last partial.
constexpr std::size_t kChunk = 1000;
constexpr std::size_t kPoints = 10'500;

gpu::Result<gpu::GpuDeformer> make_deformer(std::size_t chunk, bool staging, bool fail_device_local,
                                            std::ostream* log = nullptr) {
  gpu::GpuOptions options;
  options.chunk_points = chunk;
  options.log = log;
  gpu::detail::GpuTuning tuning;
  tuning.force_staging = staging;
  tuning.fail_device_local = fail_device_local;
  return gpu::detail::create_tuned(options, tuning);
}

// What one call gives back.
struct Output {
  std::vector<double> deformed, vectors, normals;
};

Output deform_on(gpu::GpuDeformer& deformer, const DeformFrame& frame, const BadCloud& cloud, bool mask = true) {
  Output out{std::vector<double>(cloud.rest.size()), cloud.vectors, cloud.normals};
  (void)deformer.deform_points(frame,
                               PointBuffers{cloud.rest,
                                            out.deformed,
                                            mask ? std::span<const double>(cloud.mask) : std::span<const double>(),
                                            {out.vectors},
                                            {out.normals}});
  return out;
}

Output deform_on_cpu(const DeformFrame& frame, const BadCloud& cloud) {
  Output out{std::vector<double>(cloud.rest.size()), cloud.vectors, cloud.normals};
  deform_points(frame, PointBuffers{cloud.rest, out.deformed, cloud.mask, {out.vectors}, {out.normals}});
  return out;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expect_same_bits(const Output& a, const Output& b, const std::string& what) {
  EXPECT_TRUE(same_bits(a.deformed, b.deformed)) << what << ": positions";
  EXPECT_TRUE(same_bits(a.vectors, b.vectors)) << what << ": vectors";
  EXPECT_TRUE(same_bits(a.normals, b.normals)) << what << ": normals";
}

double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a[i] - b[i]));
  return largest;
}

// Within kTolerance of the reference: positions of the rest cloud's diagonal, vectors of
// their longest input, normals of 1.
void expect_near_reference(const Output& gpu, const Output& cpu, const BadCloud& cloud) {
  Vec3 lo = Vec3::Constant(INFINITY), hi = -lo;
  double longest = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3 x(cloud.rest[3 * i], cloud.rest[3 * i + 1], cloud.rest[3 * i + 2]);
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
    longest = std::max(longest, Vec3(cloud.vectors[3 * i], cloud.vectors[3 * i + 1], cloud.vectors[3 * i + 2]).norm());
  }
  EXPECT_LE(largest_difference(gpu.deformed, cpu.deformed), kTolerance * (hi - lo).norm());
  EXPECT_LE(largest_difference(gpu.vectors, cpu.vectors), kTolerance * longest);
  EXPECT_LE(largest_difference(gpu.normals, cpu.normals), kTolerance);
}

// Frames of one rig at several poses: the same rest frames (and so the same probe centres
// and float origin) each time.
std::vector<DeformFrame> posed_frames(RandomGeometry& random, int probes, int frames) {
  std::vector<Mat4> rests;
  std::vector<double> radii;
  for (int i = 0; i < probes; ++i) {
    rests.push_back(random.frame(1.5));
    radii.push_back(random.uniform(0.5, 2.0));
  }
  std::vector<DeformFrame> out;
  for (int f = 0; f < frames; ++f) {
    DeformFrame frame;
    for (int i = 0; i < probes; ++i) {
      const ProbeParameters p = parametrise(rests[i], random.pose_of(rests[i], 1.5));
      frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
      frame.weight_probes.push_back({p.centre, radii[i], 1.0});
      frame.probe_names.push_back("p" + std::to_string(i));
    }
    out.push_back(std::move(frame));
  }
  return out;
}

// The deformers the tests share (a pipeline compiles once for each), in chunks of kChunk:
// the device's own placement, and staging forced.
struct SharedDeformers {
  std::optional<gpu::Result<gpu::GpuDeformer>> zero_copy, staged;
};

SharedDeformers& shared() {
  static SharedDeformers deformers;
  return deformers;
}

// Destroys them before main returns, while the Vulkan driver is still loaded.
class ReleaseDeformers : public ::testing::Environment {
 public:
  void TearDown() override {
    shared().staged.reset();
    shared().zero_copy.reset();
  }
};

[[maybe_unused]] ::testing::Environment* const kReleaseDeformers =
    ::testing::AddGlobalTestEnvironment(new ReleaseDeformers);

class GpuMemoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SharedDeformers& d = shared();
    if (!d.zero_copy) d.zero_copy.emplace(make_deformer(kChunk, false, false));
    if (!*d.zero_copy) GTEST_SKIP() << "no Vulkan device: " << d.zero_copy->reason();
    if (!d.staged) d.staged.emplace(make_deformer(kChunk, true, false));
    ASSERT_TRUE(*d.staged) << d.staged->reason();
    zero_copy().reset_timings();
    staged().reset_timings();
    staged().keep_input(false);
  }

  gpu::GpuDeformer& zero_copy() { return shared().zero_copy->value(); }
  gpu::GpuDeformer& staged() { return shared().staged->value(); }
  // On a device whose memory is the host's, the default is zero-copy (unless the
  // environment forces staging for the whole run: docs/gpu.md).
  bool host_memory_device() {
    const char* forced = std::getenv("PROBEDEFORM_GPU_FORCE_STAGING");
    return zero_copy().device_name().find("llvmpipe") != std::string::npos &&
           (forced == nullptr || std::string(forced) != "1");
  }
};

TEST_F(GpuMemoryTest, StagingCopiesGiveTheZeroCopyBits) {
  EXPECT_TRUE(staged().staged());
  if (host_memory_device()) {
    EXPECT_FALSE(zero_copy().staged());
  }
  RandomGeometry random(2701);
  const DeformFrame frame = testing::lie_frame(random, 8);
  BadCloud cloud = testing::random_bad_cloud(random, kPoints, -3.0, 3.0);
  const Output reference = deform_on_cpu(frame, cloud);
  const Output in_place = deform_on(zero_copy(), frame, cloud);
  const Output copied = deform_on(staged(), frame, cloud);
  expect_same_bits(copied, in_place, "staging against zero-copy");
  expect_near_reference(copied, reference, cloud);
  expect_near_reference(in_place, reference, cloud);
  const gpu::GpuTimings& t = staged().timings();
  EXPECT_EQ(t.chunks, 11u);
  EXPECT_EQ(t.submits, 11u);
  EXPECT_EQ(staged().host_fallbacks(), 0u);
  // Device time from the first timestamp to the last, within the call's wall time.
  EXPECT_GT(t.dispatch, 0.0);
  EXPECT_LE(t.dispatch, t.wall);

  // Without a mask, and a point the shader does not blend (NaN): as zero-copy, bit for bit.
  cloud = testing::with_point(cloud, 4321, 1, std::nan(""));
  expect_same_bits(deform_on(staged(), frame, cloud, false), deform_on(zero_copy(), frame, cloud, false),
                   "no mask, a NaN point");
}

TEST_F(GpuMemoryTest, DeviceMemoryShortFallsBackToHostMemoryAndSaysSoOnce) {
  std::ostringstream log;
  auto short_of_memory = make_deformer(kChunk, true, true, &log);
  ASSERT_TRUE(short_of_memory) << short_of_memory.reason();
  gpu::GpuDeformer& deformer = short_of_memory.value();
  RandomGeometry random(2702);
  const DeformFrame frame = testing::lie_frame(random, 8);
  const BadCloud cloud = testing::random_bad_cloud(random, kPoints, -3.0, 3.0);
  const Output first = deform_on(deformer, frame, cloud);
  const Output second = deform_on(deformer, frame, cloud);
  EXPECT_GT(deformer.host_fallbacks(), 0u);
  const std::string text = log.str();
  const std::string warning = "device memory ran short";
  const std::size_t at = text.find(warning);
  ASSERT_NE(at, std::string::npos) << text;
  EXPECT_EQ(text.find(warning, at + 1), std::string::npos) << "said more than once:\n" << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  const Output in_place = deform_on(zero_copy(), frame, cloud);
  expect_same_bits(first, in_place, "host-memory fallback against zero-copy");
  expect_same_bits(second, in_place, "host-memory fallback, second call");
  expect_near_reference(first, deform_on_cpu(frame, cloud), cloud);
  EXPECT_EQ(zero_copy().host_fallbacks(), 0u);
}

TEST_F(GpuMemoryTest, ASequenceSendsItsRestPositionsOnce) {
  // 2,500 points in chunks of 1000: three chunks, one a slot, each kept where it went.
  constexpr std::size_t points = 2500;
  gpu::GpuDeformer& kept = staged();
  kept.keep_input(true);
  RandomGeometry random(2703);
  const std::vector<DeformFrame> frames = posed_frames(random, 8, 4);
  const BadCloud cloud = testing::random_bad_cloud(random, points, -3.0, 3.0);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Output sequence = deform_on(kept, frames[f], cloud);
    const Output fresh = deform_on(zero_copy(), frames[f], cloud);
    expect_same_bits(sequence, fresh, "frame " + std::to_string(f) + " against a full upload");
    expect_near_reference(sequence, deform_on_cpu(frames[f], cloud), cloud);
  }
  EXPECT_EQ(kept.timings().rest_uploads, 3u);
  EXPECT_EQ(kept.timings().rest_kept, 3u * (frames.size() - 1));
  EXPECT_EQ(zero_copy().timings().rest_kept, 0u);  // not asked to keep its input

  // Other arrays (a copy at another address) go up again, and give the same bits.
  const BadCloud copy = cloud;
  const Output moved = deform_on(kept, frames[0], copy);
  EXPECT_EQ(kept.timings().rest_uploads, 6u);
  expect_same_bits(moved, deform_on(zero_copy(), frames[0], cloud), "a copy of the input");
  // And no longer kept: every call sends them.
  kept.keep_input(false);
  (void)deform_on(kept, frames[1], copy);
  EXPECT_EQ(kept.timings().rest_uploads, 9u);
}

TEST_F(GpuMemoryTest, TwoInputsAlternatedStayOnTheDeviceSideBySide) {
  // A file's shared normals' hosts and its points, a frame after another: one chunk, then
  // two, of the three slots. Each goes to slots the other does not hold, and stays there.
  auto created = make_deformer(kChunk, true, false);
  ASSERT_TRUE(created) << created.reason();
  gpu::GpuDeformer& kept = created.value();
  kept.keep_input(true);
  RandomGeometry random(2704);
  const std::vector<DeformFrame> frames = posed_frames(random, 8, 4);
  const BadCloud hosts = testing::random_bad_cloud(random, 800, -3.0, 3.0);
  const BadCloud points = testing::random_bad_cloud(random, 1500, -3.0, 3.0);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    for (const BadCloud* cloud : {&hosts, &points}) {
      const std::string what = "frame " + std::to_string(f) + (cloud == &hosts ? ", hosts" : ", points");
      expect_same_bits(deform_on(kept, frames[f], *cloud), deform_on(zero_copy(), frames[f], *cloud), what);
    }
  }
  EXPECT_EQ(kept.timings().chunks, 3u * frames.size());
  EXPECT_EQ(kept.timings().rest_uploads, 3u);
  EXPECT_EQ(kept.timings().rest_kept, 3u * (frames.size() - 1));
  // Forgetting the hosts sends them again, and leaves the points where they are.
  kept.forget_input(hosts.rest, hosts.mask);
  (void)deform_on(kept, frames[0], hosts);
  (void)deform_on(kept, frames[0], points);
  EXPECT_EQ(kept.timings().rest_uploads, 4u);
  EXPECT_EQ(kept.timings().rest_kept, 3u * frames.size() - 1);
}

TEST_F(GpuMemoryTest, AFrameOfOneChunkIsOneSubmitWithItsDescriptorsWrittenOnce) {
  auto created = make_deformer(0, false, false);
  ASSERT_TRUE(created) << created.reason();
  gpu::GpuDeformer& deformer = created.value();
  EXPECT_GE(deformer.chunk_points(), std::size_t{1} << 21);
  RandomGeometry random(2704);
  const DeformFrame frame = testing::lie_frame(random, 8);
  const BadCloud cloud = testing::random_bad_cloud(random, 20'000, -3.0, 3.0);
  (void)deform_on(deformer, frame, cloud);
  const std::size_t writes = deformer.timings().descriptor_writes;
  EXPECT_GE(writes, 1u);
  deformer.reset_timings();
  for (int f = 0; f < 3; ++f) (void)deform_on(deformer, frame, cloud);
  EXPECT_EQ(deformer.timings().chunks, 3u);
  EXPECT_EQ(deformer.timings().submits, 3u);
  EXPECT_EQ(deformer.timings().descriptor_writes, 0u);  // the same buffers as the first call's
}

}  // namespace
}  // namespace probedeform
