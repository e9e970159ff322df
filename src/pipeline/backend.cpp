#include "pipeline/backend.hpp"

#include "gpu/device_list.hpp"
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
  if (backend && *backend != "auto" && *backend != "vulkan" && *backend != "simd" && *backend != "cpu") {
    throw InputError("--backend: expected auto, vulkan, simd or cpu, got '" + *backend + "'");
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
  if (request.backend == "vulkan" || request.device) {
    gpu::Result<Backend> backend = vulkan(request.device);
    if (backend) return std::move(backend.value());
    throw UnsupportedError("--backend vulkan: " + backend.reason());
  }
  return choose_automatically(log);
}

Backend Backend::choose_automatically(std::ostream& log) {
  const gpu::DeviceList list = gpu::list_devices();
  std::string why = list.error.empty() ? "no usable Vulkan device" : "no Vulkan device (" + list.error + ")";
  for (const gpu::DeviceReport& device : list.devices) {
    if (!device.usable) continue;
    if (device.type == "CPU") {
      why = "the only Vulkan device, " + device.name + ", runs on the CPU, slower than simd";
      break;
    }
    gpu::Result<Backend> gpu_backend = vulkan(std::to_string(device.index));
    if (gpu_backend) {
      Backend chosen = std::move(gpu_backend.value());
      chosen.choice_note_ = "probedeform: backend: " + chosen.description() + ", chosen by auto: a Vulkan GPU";
      return chosen;
    }
    why = device.name + " failed: " + gpu_backend.reason();
    break;
  }
  Backend chosen = simd(log);
  chosen.choice_note_ = "probedeform: backend: " + chosen.description() + ", chosen by auto: " + why;
  return chosen;
}

std::string Backend::description() const {
  if (gpu_) return "vulkan (" + gpu_->device_name() + ")";
  return simd_ ? simd_->description() : "cpu";
}

std::size_t Backend::batch_points() const { return gpu_ ? kGpuBatchChunks * gpu_->chunk_points() : kCpuBatchPoints; }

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
    isolated_ += gpu_->deform_points(frame, points);
  } else if (simd_) {
    note_reference(frame.blend);
    isolated_ += simd_->deform_points(frame, points);
  } else {
    isolated_ += deform_isolated(frame, points);
  }
}

void Backend::add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                  std::span<const double> rest, std::span<const double> mask,
                                  std::span<double> velocity) {
  // Its points are the deform call's, counted there.
  if (gpu_) {
    (void)gpu_->add_motion_velocity(before, after, fps, rest, mask, velocity);
  } else if (simd_) {
    note_reference(before.blend);
    (void)simd_->add_motion_velocity(before, after, fps, rest, mask, velocity);
  } else {
    (void)add_motion_velocity_isolated(before, after, fps, rest, mask, velocity);
  }
}

}  // namespace probedeform
