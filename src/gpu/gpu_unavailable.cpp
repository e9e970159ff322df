// The Vulkan backend in a build without Vulkan (PROBEDEFORM_WITH_VULKAN=OFF; this file
// replaces the folder's others there): no device is listed, and asking for one fails with
// the reason, which --backend vulkan reports as one error line; auto takes simd.
#include <stdexcept>

#include "gpu/device_list.hpp"
#include "gpu/gpu_deformer.hpp"
#include "gpu/transform_floor.hpp"

namespace probedeform::gpu {

namespace {

const char* const kNoVulkan = "this build has no Vulkan support (PROBEDEFORM_WITH_VULKAN=OFF)";

// No GpuDeformer is ever made, so its members cannot be reached.
[[noreturn]] void unreachable() { throw std::logic_error(kNoVulkan); }

}  // namespace

class GpuDeformer::Impl {};

DeviceList list_devices() { return DeviceList{{}, kNoVulkan}; }

Result<FloorTiming> time_transform_floor(const std::optional<std::string>&, std::size_t, int, FloorPlacement) {
  return Result<FloorTiming>::failure(kNoVulkan);
}

Result<GpuDeformer> GpuDeformer::create(const GpuOptions&) { return Result<GpuDeformer>::failure(kNoVulkan); }

namespace detail {
Result<GpuDeformer> create_tuned(const GpuOptions&, const GpuTuning&) {
  return Result<GpuDeformer>::failure(kNoVulkan);
}
}  // namespace detail

GpuDeformer::GpuDeformer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuDeformer::GpuDeformer(GpuDeformer&&) noexcept = default;
GpuDeformer& GpuDeformer::operator=(GpuDeformer&&) noexcept = default;
GpuDeformer::~GpuDeformer() = default;

const std::string& GpuDeformer::device_name() const { unreachable(); }
std::size_t GpuDeformer::chunk_points() const { unreachable(); }
IsolatedPoints GpuDeformer::deform_points(const DeformFrame&, const PointBuffers&) { unreachable(); }
void GpuDeformer::prepare(const DeformFrame&, bool, std::size_t, std::size_t) { unreachable(); }
IsolatedPoints GpuDeformer::add_motion_velocity(const DeformFrame&, const DeformFrame&, double, std::span<const double>,
                                                std::span<const double>, std::span<double>) {
  unreachable();
}
void GpuDeformer::keep_input(bool) { unreachable(); }
void GpuDeformer::forget_input(std::span<const double>, std::span<const double>) { unreachable(); }
bool GpuDeformer::staged() const { unreachable(); }
std::size_t GpuDeformer::host_fallbacks() const { unreachable(); }
const GpuTimings& GpuDeformer::timings() const { unreachable(); }
void GpuDeformer::reset_timings() { unreachable(); }
GpuStartup GpuDeformer::startup() const { unreachable(); }
std::size_t GpuDeformer::validation_messages() const { unreachable(); }

}  // namespace probedeform::gpu
