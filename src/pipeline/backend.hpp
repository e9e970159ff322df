#pragma once
// The deformer a command runs on, chosen once at the entry point (docs/cli.md): by default
// (auto) a Vulkan GPU where there is one, else the native float kernel on the CPU's vector
// units (simd/simd_deformer.hpp; blend modes other than lie take the CPU reference there);
// --backend vulkan for any Vulkan device, lavapipe included; --backend cpu for the
// double-precision reference.
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <utility>

#include "deform/deform_frame.hpp"
#include "deform/point_isolation.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/gpu_deformer.hpp"
#include "simd/simd_deformer.hpp"

namespace probedeform {

struct BackendRequest {
  std::optional<std::string> backend;  // "auto" (as none), "vulkan", "simd" or "cpu"
  std::optional<std::string> device;   // --device NAME|INDEX (implies an explicit vulkan)
};

class Backend {
 public:
  // Throws InputError for an unknown backend, and UnsupportedError where the Vulkan backend
  // was asked for explicitly and no device can be used. auto (the default) takes a Vulkan
  // GPU (discrete, integrated or virtual) where there is one, else simd, which beats a CPU
  // Vulkan driver such as lavapipe; what it chose and why is choice_note(), for the caller
  // to print once. The simd backend writes its note to `log` later (`log` must outlive the
  // Backend).
  static Backend choose(const BackendRequest& request, std::ostream& log);
  // Throws InputError unless `backend` is none, "auto", "vulkan", "simd" or "cpu": what choose checks first,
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

  // Every backend isolates the points it must not blend (deform/point_isolation.hpp) and
  // throws NonFinitePointError for a point whose result is not finite (its index in
  // `points`); take_isolated_points() then counts what it isolated.
  void deform_points(const DeformFrame& frame, const PointBuffers& points);
  // Readies deform_points for such points (the Vulkan backend compiles its pipeline).
  void prepare(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals);
  void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                           std::span<const double> rest, std::span<const double> mask, std::span<double> velocity);
  // The points the calls since the last take left unchanged or computed in double; a
  // velocity call's points are counted by its deform call and not again.
  IsolatedPoints take_isolated_points() { return std::exchange(isolated_, IsolatedPoints{}); }
  // Points deformed through simd() directly (TypedBatch::deform_one_pass), counted as this
  // backend's own calls count theirs.
  void count_isolated(const IsolatedPoints& points) { isolated_ += points; }
  gpu::GpuDeformer* gpu() { return gpu_ ? &*gpu_ : nullptr; }
  const simd::SimdDeformer* simd() const { return simd_ ? &*simd_ : nullptr; }
  // One line, "probedeform: backend: ...", where auto chose; empty otherwise.
  const std::string& choice_note() const { return choice_note_; }

 private:
  Backend() = default;
  // auto: a Vulkan GPU, else simd, with choice_note_ saying which and why.
  static Backend choose_automatically(std::ostream& log);
  explicit Backend(gpu::GpuDeformer deformer) : gpu_(std::move(deformer)) {}
  Backend(simd::SimdDeformer deformer, std::ostream& log) : simd_(deformer), log_(&log) {}
  // The simd backend's note that a blend mode runs on the CPU reference, once, on log_.
  void note_reference(BlendMode mode);
  std::optional<gpu::GpuDeformer> gpu_;
  std::optional<simd::SimdDeformer> simd_;
  std::ostream* log_ = nullptr;  // the simd backend's; a pointer, so that Backend stays movable
  bool noted_reference_ = false;
  IsolatedPoints isolated_;
  std::string choice_note_;
};

}  // namespace probedeform
