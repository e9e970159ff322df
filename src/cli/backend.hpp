#pragma once
// The deformer a command runs on, chosen once at the entry point (shared/spec/cli.md):
// the Vulkan device by default, the CPU's double-precision reference with --backend cpu,
// the native float kernel on the CPU's vector units with --backend simd
// (simd/simd_deformer.hpp; blend modes other than lie take the CPU reference), and the CPU
// where no Vulkan device can be created and none was asked for by name: each said once on
// the log.
#include <optional>
#include <ostream>
#include <span>
#include <string>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/gpu_deformer.hpp"
#include "simd/simd_deformer.hpp"

namespace probedeform {

struct BackendRequest {
  std::optional<std::string> backend;  // "vulkan", "simd" or "cpu"; none: vulkan, falling back to the CPU
  std::optional<std::string> device;   // --device NAME|INDEX (implies an explicit vulkan)
};

class Backend {
 public:
  // Throws InputError for an unknown backend, and UnsupportedError where the Vulkan backend
  // was asked for explicitly and no device can be used; writes the fallback line to `log`,
  // and the simd backend writes its note there later (`log` must outlive the Backend).
  static Backend choose(const BackendRequest& request, std::ostream& log);
  // Throws InputError unless `backend` is none, "vulkan", "simd" or "cpu": what choose checks first,
  // for commands that check their options before reading anything.
  static void check_name(const std::optional<std::string>& backend);
  // The Vulkan backend or the reason there is none.
  static gpu::Result<Backend> vulkan(const std::optional<std::string>& device);
  static Backend cpu() { return Backend(); }
  // Its note that a blend mode runs on the CPU reference goes to `log`, which must outlive it.
  static Backend simd(std::ostream& log) { return Backend(simd::SimdDeformer(), log); }

  bool is_vulkan() const { return gpu_.has_value(); }
  bool is_simd() const { return simd_.has_value(); }
  // Neither: the double-precision reference that --check compares the others with.
  bool is_cpu() const { return !gpu_ && !simd_; }
  // "vulkan (llvmpipe (LLVM 15.0.6, 256 bits))", "simd (avx512, 2 threads)" or "cpu".
  std::string description() const;
  // Points per deform_points call that keep the backend busy: the GPU overlaps the chunks
  // within one call only.
  std::size_t batch_points() const;

  void deform_points(const DeformFrame& frame, const PointBuffers& points);
  // Readies deform_points for such points (the Vulkan backend compiles its pipeline).
  void prepare(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals);
  void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                           std::span<const double> rest, std::span<const double> mask,
                           std::span<double> velocity);
  gpu::GpuDeformer* gpu() { return gpu_ ? &*gpu_ : nullptr; }

 private:
  Backend() = default;
  explicit Backend(gpu::GpuDeformer deformer) : gpu_(std::move(deformer)) {}
  Backend(simd::SimdDeformer deformer, std::ostream& log) : simd_(deformer), log_(&log) {}
  // The simd backend's note that a blend mode runs on the CPU reference, once, on log_.
  void note_reference(BlendMode mode);
  std::optional<gpu::GpuDeformer> gpu_;
  std::optional<simd::SimdDeformer> simd_;
  std::ostream* log_ = nullptr;  // the simd backend's; a pointer, so that Backend stays movable
  bool noted_reference_ = false;
};

}  // namespace probedeform
