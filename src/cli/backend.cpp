#include "cli/backend.hpp"

#include "util/error.hpp"

namespace probedeform {

namespace {

// One deform_points call per million points on the CPU (cpu or simd), so that a progress
// bar moves.
constexpr std::size_t kCpuBatchPoints = std::size_t{1} << 20;
// On the GPU, two chunks per call: uploads, dispatches and downloads still overlap, and a
// batch's host buffers stay small (10M-point VDB cache on lavapipe: 4 chunks 6.5-6.8 s and
// 1.40 GiB, 2 chunks 5.5-5.8 s and 1.14 GiB).
constexpr std::size_t kGpuBatchChunks = 2;

}  // namespace

gpu::Result<Backend> Backend::vulkan(const std::optional<std::string>& device) {
  gpu::GpuOptions options;
  options.device = device;
  gpu::Result<gpu::GpuDeformer> deformer = gpu::GpuDeformer::create(options);
  if (!deformer) return gpu::Result<Backend>::failure(deformer.reason());
  return Backend(std::move(deformer.value()));
}

void Backend::check_name(const std::optional<std::string>& backend) {
  if (backend && *backend != "vulkan" && *backend != "simd" && *backend != "cpu") {
    throw InputError("--backend: expected vulkan, simd or cpu, got '" + *backend + "'");
  }
}

Backend Backend::choose(const BackendRequest& request, std::ostream& log) {
  check_name(request.backend);
  if (request.backend == "cpu") {
    if (request.device) throw InputError("--device: chooses a Vulkan device, and --backend is cpu");
    return cpu();
  }
  if (request.backend == "simd") {
    if (request.device) throw InputError("--device: chooses a Vulkan device, and --backend is simd");
    return simd(log);
  }
  gpu::Result<Backend> backend = vulkan(request.device);
  if (backend) return std::move(backend.value());
  if (request.backend || request.device) {
    throw UnsupportedError("--backend vulkan: " + backend.reason());
  }
  log << "probedeform: no Vulkan device (" << backend.reason() << "); deforming on the CPU\n";
  return cpu();
}

std::string Backend::description() const {
  if (gpu_) return "vulkan (" + gpu_->device_name() + ")";
  return simd_ ? simd_->description() : "cpu";
}

std::size_t Backend::batch_points() const {
  return gpu_ ? kGpuBatchChunks * gpu_->chunk_points() : kCpuBatchPoints;
}

void Backend::prepare(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals) {
  if (gpu_) gpu_->prepare(frame, has_mask, vectors, normals);
}

void Backend::note_reference(BlendMode mode) {
  if (simd::SimdDeformer::blends(mode) || noted_reference_) return;
  noted_reference_ = true;
  *log_ << "probedeform: note: --backend simd blends lie only; " << blend_mode_name(mode)
         << " runs on the CPU reference\n";
}

void Backend::deform_points(const DeformFrame& frame, const PointBuffers& points) {
  if (gpu_) {
    gpu_->deform_points(frame, points);
  } else if (simd_) {
    note_reference(frame.blend);
    simd_->deform_points(frame, points);
  } else {
    probedeform::deform_points(frame, points);
  }
}

void Backend::add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                  std::span<const double> rest, std::span<const double> mask,
                                  std::span<double> velocity) {
  if (gpu_) {
    gpu_->add_motion_velocity(before, after, fps, rest, mask, velocity);
  } else if (simd_) {
    note_reference(before.blend);
    simd_->add_motion_velocity(before, after, fps, rest, mask, velocity);
  } else {
    probedeform::add_motion_velocity(before, after, fps, rest, mask, velocity);
  }
}

}  // namespace probedeform
