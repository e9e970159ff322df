// Throughput of the vertex deformer on a Vulkan device (gpu::GpuDeformer, the default
// device: lavapipe here) beside the CPU backend (deform_points, every core TBB is given) in
// the same run: 10M points, 8 probes, every blend mode, in points per second
// (items_per_second, wall clock).
//
//   cmake --build build-perf --target bench_gpu_deform
//   LP_NUM_THREADS=2 build-perf/bench/bench_gpu_deform --benchmark_min_time=2
//                    --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// (--benchmark_filter=gpu/ or =cpu/ for one backend; --benchmark_min_time takes seconds.)
// LP_NUM_THREADS=2 gives lavapipe the two cores the CPU backend uses. On a shared machine
// read the `_max` rows of items_per_second: other work only ever slows a run down.
//
// Aims: gpu/lie at least 3x cpu/lie; gpu/lie at most 2x the time of gpu/linear;
// gpu/lie's dispatch alone at least 75M points/s (a plain GLSL shader of the same math, 8
// probes, on lavapipe with two threads), against about 230M for the same math as native
// AVX-512 C++. A summary of the three is printed on stderr after the run.
//
// After the rows, on stderr: the default device's start-up (instance, device, pipelines),
// which no row times. Counters of the gpu/ rows, from GpuTimings, per iteration: upload_seconds (convert and
// copy into mapped memory), dispatch_seconds (the shader, timestamp queries),
// download_seconds (copy back and convert), chunks; dispatch_points_per_second is the
// shader alone. Chunks overlap, so the phases sum to more than the wall time. Every row:
// points_per_cpu_second divides by the CPU time of the whole process (TBB workers and
// llvmpipe threads alike). Each gpu/ row first deforms a few points untimed, as a warm-up:
// the first dispatch of a pipeline compiles it (40-210 ms on lavapipe).
//
// Names: gpu/<mode>, cpu/<mode>; gpu/lie+all and cpu/lie+all add a mask, one vector and one
// normal attribute. gpu/<mode>/probes:<M>: the first kProbeRowPoints points with
// M = 1, 8, 64, 512 probes (the first M of the same seeded draw), for the dispatch's cost
// against the probe count: read dispatch_points_per_second.
//
// gpu/grid/... (many probes), cutoff weights (power 2, linear), lie and
// linear, the scene's first P points (P = 1M, 10M; in [-3, 3]³):
//   gpu/grid/<mode>/probes:8/points:P      the scene's 8 probes, radius 12: every probe
//                                          reaches every point (straight-line passes);
//   gpu/grid/<mode>/probes:10648/points:P  22³ probes on a jittered lattice over the box,
//                                          radius for about 8 in reach: the probe grid;
//   gpu/grid/<mode>/probes:10648/brute     the same rig with every probe visited
//                                          (GpuTuning::probe_grid = false), on 20k points;
//   gpu/grid/<mode>/probes:10648/points:1000000/storage  the grid read from the storage
//                                          buffer instead of the texel views
//                                          (GpuTuning::texel_records = false);
//   gpu/grid/<mode>/probes:10648/points:1000000/memory_order  the points sent in memory
//                                          order, not grid order (GpuTuning::grid_order
//                                          = false);
//   gpu/grid/<mode>/probes:8/points:1000000/looped  the 8 probes visited in the shader's loop,
//                                          read as texels as the grid's candidates are, not
//                                          as straight-line code (GpuTuning::straight_line
//                                          = false): what any loop costs, grid or not.
// Counters: dispatch_points_per_second, points_per_cpu_second (the process's CPU time, the
// steadier figure on a shared machine), weights_seconds (host: records and grid per
// iteration), texel_chunks (chunks whose grid was read as texels), in_reach and candidates
// (mean probes reaching a point and mean cell list, over 10k points). The summary prints each 10648-probe row's rate
// over the 8-probe row's (the aim: at least 0.5). Memory: the scene is about 0.8 GB (positions, mask, vector, normal),
// each row adds 240 MB of output (and 480 MB of attribute copies for lie+all).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include "bench_scene.hpp"
#include "deform/vertex_deformer.hpp"
#include "google_benchmark_main.hpp"
#include "gpu/gpu_deformer.hpp"
#include "gpu/gpu_tuning.hpp"
#include "math/blend.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {
namespace {

constexpr std::size_t kPoints = 10'000'000;
constexpr int kProbes = 8;
// The warm-up deforms this many points: enough for one full dispatch, few enough not to
// double the run's length at a slow shader's speed.
constexpr std::size_t kWarmUpPoints = 65'536;
// The gpu/<mode>/probes:<M> rows: their probe counts, and how many of the scene's points they
// deform: as many as bench_math's deform_points rows (the CPU at the same counts), and few
// enough for lavapipe past the shader's 32 unrolled probes (a loop there: about 0.1M points/s
// at 512 probes, so about a second per deform).
constexpr std::array<int, 4> kProbeCounts = {1, 8, 64, 512};
constexpr std::size_t kProbeRowPoints = 100'000;

// The Vulkan backend's aims, which the summary checks.
constexpr double kAimSpeedUpOverCpu = 3.0;            // gpu/lie against cpu/lie
constexpr double kAimLieCostOverLinear = 2.0;         // time of gpu/lie over gpu/linear
constexpr double kAimDispatchPointsPerSecond = 75e6;  // plain GLSL shader, lavapipe, 2 threads
constexpr double kNativePointsPerSecond = 230e6;      // the same math, native AVX-512 C++

const bench::Scene& scene() {
  static const bench::Scene s = bench::make_scene(kPoints, kProbes, true);
  return s;
}

// The default device, made on first use (a cpu/-only run needs none) and released by main
// before the Vulkan driver unloads.
std::optional<gpu::Result<gpu::GpuDeformer>>& device_holder() {
  static std::optional<gpu::Result<gpu::GpuDeformer>> device;
  return device;
}

gpu::Result<gpu::GpuDeformer>& device() {
  auto& holder = device_holder();
  if (!holder) holder.emplace(gpu::GpuDeformer::create());
  return *holder;
}

// The best points per wall-clock second seen for each row, and the best dispatch-only rate
// of each gpu/ row, for the summary.
std::map<std::string, double>& best_rates() {
  static std::map<std::string, double> rates;
  return rates;
}

void record(const std::string& name, double rate) {
  double& best = best_rates()[name];
  best = std::max(best, rate);
}

// The best rate recorded for `name` this run, or none.
std::optional<double> best_rate(const std::string& name) {
  const auto& rates = best_rates();
  const auto found = rates.find(name);
  if (found == rates.end() || found->second <= 0.0) return std::nullopt;
  return found->second;
}

// CPU time of every thread of this process, in seconds.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The buffers of one row: output positions, and with every feature the scene's mask and
// copies of its vector and normal (deformed in place, so refreshed before each deform).
struct RowBuffers {
  std::vector<double> out = std::vector<double>(3 * kPoints);
  std::vector<double> vectors, normals;
  PointBuffers points{scene().rest, out, {}, {}, {}};

  explicit RowBuffers(bool every_feature) {
    if (!every_feature) return;
    points.mask = scene().mask;
    refresh();
  }
  void refresh() {
    vectors = scene().vectors;
    normals = scene().normals;
    points.vectors = {vectors};
    points.normals = {normals};
  }
};

// The first `n` points of `points`, attributes and mask included.
PointBuffers first_points(const PointBuffers& points, std::size_t n) {
  PointBuffers slice{points.rest.first(3 * n),
                     points.deformed.first(3 * n),
                     points.mask.empty() ? points.mask : points.mask.first(n),
                     {},
                     {}};
  for (const auto& v : points.vectors) slice.vectors.push_back(v.first(3 * n));
  for (const auto& v : points.normals) slice.normals.push_back(v.first(3 * n));
  return slice;
}

// One benchmark loop around `deform` (which deforms all kPoints once): attributes refreshed
// outside the timing, the wall and CPU time of the deforms themselves summed.
template <class Deform>
void run_loop(benchmark::State& state, bool every_feature, RowBuffers& buffers, double& wall_seconds,
              double& cpu_seconds, Deform deform) {
  for (auto _ : state) {
    if (every_feature) {
      state.PauseTiming();
      buffers.refresh();
      state.ResumeTiming();
    }
    const double cpu_start = process_cpu_seconds();
    const auto wall_start = std::chrono::steady_clock::now();
    deform();
    wall_seconds += seconds_since(wall_start);
    cpu_seconds += process_cpu_seconds() - cpu_start;
    benchmark::DoNotOptimize(buffers.out.data());
    benchmark::ClobberMemory();
  }
}

void report_rates(benchmark::State& state, const std::string& name, double wall_seconds, double cpu_seconds) {
  const double points = static_cast<double>(state.iterations()) * static_cast<double>(kPoints);
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
  state.counters["points_per_cpu_second"] = points / cpu_seconds;
  record(name, points / wall_seconds);
}

void gpu_deform(benchmark::State& state, std::string name, BlendMode mode, bool every_feature) {
  gpu::Result<gpu::GpuDeformer>& created = device();
  if (!created) {
    state.SkipWithError(("no Vulkan device: " + created.reason()).c_str());
    return;
  }
  gpu::GpuDeformer& deformer = created.value();
  const DeformFrame frame = bench::make_frame(scene(), mode);
  RowBuffers buffers(every_feature);
  // Warm-up: the first dispatch of this mode's pipeline compiles it.
  deformer.deform_points(frame, first_points(buffers.points, kWarmUpPoints));
  deformer.reset_timings();
  double wall_seconds = 0.0, cpu_seconds = 0.0;
  run_loop(state, every_feature, buffers, wall_seconds, cpu_seconds,
           [&] { deformer.deform_points(frame, buffers.points); });
  report_rates(state, name, wall_seconds, cpu_seconds);

  const gpu::GpuTimings& t = deformer.timings();
  const double iterations = static_cast<double>(state.iterations());
  state.counters["upload_seconds"] = t.upload / iterations;
  state.counters["dispatch_seconds"] = t.dispatch / iterations;
  state.counters["download_seconds"] = t.download / iterations;
  state.counters["chunks"] = static_cast<double>(t.chunks) / iterations;
  if (t.dispatch > 0.0) {
    const double dispatch_rate = static_cast<double>(t.points) / t.dispatch;
    state.counters["dispatch_points_per_second"] = dispatch_rate;
    record(name + " dispatch", dispatch_rate);
  }
  state.SetLabel(deformer.device_name());
}

// The gpu/<mode>/probes:<M> rows: `probe_count` probes on the first kProbeRowPoints points.
void gpu_probes(benchmark::State& state, BlendMode mode, int probe_count) {
  gpu::Result<gpu::GpuDeformer>& created = device();
  if (!created) {
    state.SkipWithError(("no Vulkan device: " + created.reason()).c_str());
    return;
  }
  gpu::GpuDeformer& deformer = created.value();
  const DeformFrame frame = bench::make_frame(bench::make_scene(0, probe_count, false), mode);
  RowBuffers buffers(false);
  const PointBuffers points = first_points(buffers.points, kProbeRowPoints);
  deformer.deform_points(frame, first_points(points, kWarmUpPoints));  // compiles the pipeline
  deformer.reset_timings();
  for (auto _ : state) {
    deformer.deform_points(frame, points);
    benchmark::DoNotOptimize(buffers.out.data());
    benchmark::ClobberMemory();
  }
  const double iterations = static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(iterations) * static_cast<std::int64_t>(kProbeRowPoints));
  const gpu::GpuTimings& t = deformer.timings();
  state.counters["dispatch_seconds"] = t.dispatch / iterations;
  if (t.dispatch > 0.0) {
    state.counters["dispatch_points_per_second"] = static_cast<double>(t.points) / t.dispatch;
  }
  state.SetLabel(deformer.device_name());
}

void cpu_deform(benchmark::State& state, std::string name, BlendMode mode, bool every_feature) {
  const DeformFrame frame = bench::make_frame(scene(), mode);
  RowBuffers buffers(every_feature);
  double wall_seconds = 0.0, cpu_seconds = 0.0;
  run_loop(state, every_feature, buffers, wall_seconds, cpu_seconds, [&] { deform_points(frame, buffers.points); });
  report_rates(state, name, wall_seconds, cpu_seconds);
  state.counters["threads"] = tbb::this_task_arena::max_concurrency();
}

double largest(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double smallest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// ---------------------------------------------------------------------------------------
// gpu/grid/: many probes, a few in reach.

constexpr int kLatticePerAxis = 22;         // 22³ = 10,648 probes
constexpr double kInReach = 8.0;            // probes reaching a point, inside the box
constexpr double kAllInReachRadius = 12.0;  // > 5√3: 8 probes in [-2, 2]³ reach all of [-3, 3]³
constexpr std::size_t kBrutePoints = 20'000;
constexpr std::size_t kReachSample = 10'000;

WeightConfig cutoff_weights() {
  WeightConfig w;
  w.rotation.falloff = Falloff::Cutoff;
  w.stretch = w.translation = w.rotation;
  return w;
}

// The scene's 8 probes, each reaching every point.
DeformFrame all_in_reach_frame(BlendMode mode) {
  DeformFrame frame = bench::make_frame(scene(), mode);
  frame.weights = cutoff_weights();
  for (WeightProbe& p : frame.weight_probes) p.radius = kAllInReachRadius;
  return frame;
}

// 22³ probes on a lattice over [-3, 3]³, jittered by up to 0.3 spacings, posed as the
// scene's probes are, radii about the one whose sphere holds kInReach lattice cells.
DeformFrame lattice_frame(BlendMode mode) {
  RandomGeometry random(bench::kSceneSeed + 6);
  const double spacing = 6.0 / kLatticePerAxis;
  const double radius = spacing * std::cbrt(3.0 * kInReach / (4.0 * std::numbers::pi));
  DeformFrame frame;
  frame.blend = mode;
  frame.weights = cutoff_weights();
  for (int iz = 0; iz < kLatticePerAxis; ++iz) {
    for (int iy = 0; iy < kLatticePerAxis; ++iy) {
      for (int ix = 0; ix < kLatticePerAxis; ++ix) {
        const Vec3 centre =
            (Vec3(ix, iy, iz).array() + 0.5).matrix() * spacing - Vec3::Constant(3.0) + random.vector(0.3 * spacing);
        const Mat4 rest = make_affine(random.rotation(std::numbers::pi) * random.stretch(0.6, 1.6), centre);
        const Mat3 change = random.rotation(1.5) * random.stretch(0.7, 1.4);
        const Mat4 pose = make_affine(change * linear_part(rest), centre + random.vector(0.5));
        frame.probes.push_back(prepare_blend_probe(mode, parametrise(rest, pose), "p"));
        frame.weight_probes.push_back({centre, radius * random.uniform(0.9, 1.1), random.uniform(0.5, 1.5)});
      }
    }
  }
  return frame;
}

// Mean probes reaching a point, and mean candidates of its cell, over the first points.
std::pair<double, double> reach_statistics(const DeformFrame& frame) {
  const double factor = reach_factor(frame.weights).value();
  const ProbeGrid grid(frame.weight_probes, factor);
  double reached = 0.0, candidates = 0.0;
  for (std::size_t i = 0; i < kReachSample; ++i) {
    const Vec3 x(scene().rest[3 * i], scene().rest[3 * i + 1], scene().rest[3 * i + 2]);
    for (const std::uint32_t p : grid.candidates(x)) {
      const WeightProbe& probe = frame.weight_probes[p];
      reached += (x - probe.centre).norm() < factor * probe.radius ? 1.0 : 0.0;
    }
    candidates += static_cast<double>(grid.candidates(x).size());
  }
  return {reached / kReachSample, candidates / kReachSample};
}

// Which deformer a grid row runs on: the default one (device()), or one with a switch of
// gpu/gpu_tuning.hpp turned off: every probe visited (probe_grid), the grid read from the
// storage buffer (texel_records), the points in memory order (grid_order), a small rig in
// the loop (straight_line); or the device-local buffers and staging copies of a discrete GPU
// (force_staging), sending the rest positions every call (Staged) or once (Kept,
// GpuDeformer::keep_input).
enum class GridDevice { Default, Brute, Storage, MemoryOrder, Looped, Staged, Kept };

// The variants' deformers, made on first use; reset in main().
std::array<std::optional<gpu::Result<gpu::GpuDeformer>>, 6>& variant_device_holders() {
  static std::array<std::optional<gpu::Result<gpu::GpuDeformer>>, 6> devices;
  return devices;
}

gpu::Result<gpu::GpuDeformer>& grid_device(GridDevice which) {
  if (which == GridDevice::Default) return device();
  auto& holder = variant_device_holders()[static_cast<std::size_t>(which) - 1];
  if (!holder) {
    gpu::detail::GpuTuning tuning;
    tuning.probe_grid = which != GridDevice::Brute;
    tuning.texel_records = which != GridDevice::Storage;
    tuning.grid_order = which != GridDevice::MemoryOrder;
    tuning.straight_line = which != GridDevice::Looped;
    tuning.force_staging = which == GridDevice::Staged || which == GridDevice::Kept;
    holder.emplace(gpu::detail::create_tuned({}, tuning));
    if (*holder && which == GridDevice::Kept) holder->value().keep_input(true);
  }
  return *holder;
}

void gpu_grid(benchmark::State& state, std::string name, BlendMode mode, bool lattice, GridDevice which,
              std::size_t point_count) {
  gpu::Result<gpu::GpuDeformer>& created = grid_device(which);
  if (!created) {
    state.SkipWithError(("no Vulkan device: " + created.reason()).c_str());
    return;
  }
  gpu::GpuDeformer& deformer = created.value();
  const DeformFrame frame = lattice ? lattice_frame(mode) : all_in_reach_frame(mode);
  RowBuffers buffers(false);
  const PointBuffers points = first_points(buffers.points, point_count);
  deformer.deform_points(frame, first_points(points, std::min(point_count, kWarmUpPoints)));
  deformer.reset_timings();
  double wall_seconds = 0.0, cpu_seconds = 0.0;
  for (auto _ : state) {
    const double cpu_start = process_cpu_seconds();
    const auto start = std::chrono::steady_clock::now();
    deformer.deform_points(frame, points);
    wall_seconds += seconds_since(start);
    cpu_seconds += process_cpu_seconds() - cpu_start;
    benchmark::DoNotOptimize(buffers.out.data());
    benchmark::ClobberMemory();
  }
  const double iterations = static_cast<double>(state.iterations());
  const double total = iterations * static_cast<double>(point_count);
  state.SetItemsProcessed(static_cast<std::int64_t>(total));
  record(name, total / wall_seconds);
  // CPU time of the whole process (llvmpipe's threads included): on a shared machine the
  // steadier measure of the work, since waiting for a core costs wall time only.
  state.counters["points_per_cpu_second"] = total / cpu_seconds;
  record(name + " cpu", total / cpu_seconds);
  const gpu::GpuTimings& t = deformer.timings();
  state.counters["dispatch_seconds"] = t.dispatch / iterations;
  state.counters["weights_seconds"] = t.weights / iterations;
  state.counters["grid_chunks"] = static_cast<double>(t.grid_chunks) / iterations;
  state.counters["texel_chunks"] = static_cast<double>(t.texel_chunks) / iterations;
  state.counters["submits"] = static_cast<double>(t.submits) / iterations;
  state.counters["rest_uploads"] = static_cast<double>(t.rest_uploads) / iterations;
  if (t.dispatch > 0.0) {
    const double dispatch_rate = static_cast<double>(t.points) / t.dispatch;
    state.counters["dispatch_points_per_second"] = dispatch_rate;
    record(name + " dispatch", dispatch_rate);
  }
  const auto [in_reach, candidates] = reach_statistics(frame);
  state.counters["in_reach"] = in_reach;
  state.counters["candidates"] = candidates;
  state.SetLabel(deformer.device_name());
}

constexpr std::array<std::size_t, 2> kGridRowPoints = {1'000'000, 10'000'000};

std::string grid_row_name(BlendMode mode, const std::string& rest) {
  return "gpu/grid/" + std::string(blend_mode_name(mode)) + "/" + rest;
}

std::string lattice_probes_label() {
  return "probes:" + std::to_string(kLatticePerAxis * kLatticePerAxis * kLatticePerAxis);
}

void register_grid_benchmarks() {
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear}) {
    const auto add = [&](const std::string& rest, bool lattice, GridDevice which, std::size_t points) {
      const std::string name = grid_row_name(mode, rest);
      benchmark::RegisterBenchmark(name.c_str(), gpu_grid, name, mode, lattice, which, points)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->ComputeStatistics("max", largest)
          ->ComputeStatistics("min", smallest);
    };
    for (const std::size_t points : kGridRowPoints) {
      const std::string count = "points:" + std::to_string(points);
      add("probes:8/" + count, false, GridDevice::Default, points);
      add(lattice_probes_label() + "/" + count, true, GridDevice::Default, points);
    }
    const std::string million = lattice_probes_label() + "/points:" + std::to_string(kGridRowPoints[0]);
    add(million + "/storage", true, GridDevice::Storage, kGridRowPoints[0]);
    add(million + "/memory_order", true, GridDevice::MemoryOrder, kGridRowPoints[0]);
    add("probes:8/points:" + std::to_string(kGridRowPoints[0]) + "/looped", false, GridDevice::Looped,
        kGridRowPoints[0]);
    add("probes:8/points:" + std::to_string(kGridRowPoints[0]) + "/staged", false, GridDevice::Staged,
        kGridRowPoints[0]);
    add("probes:8/points:" + std::to_string(kGridRowPoints[0]) + "/kept", false, GridDevice::Kept, kGridRowPoints[0]);
    add(lattice_probes_label() + "/brute", true, GridDevice::Brute, kBrutePoints);
  }
}

void print_grid_summary() {
  bool header = false;
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear}) {
    for (const std::size_t points : kGridRowPoints) {
      for (const std::string suffix : {"", " dispatch", " cpu"}) {
        const std::string count = "points:" + std::to_string(points);
        const auto few = best_rate(grid_row_name(mode, "probes:8/" + count) + suffix);
        const auto many = best_rate(grid_row_name(mode, lattice_probes_label() + "/" + count) + suffix);
        if (!few || !many) continue;
        if (!header) {
          std::fprintf(stderr, "\nMany probes against 8 (best of this run; cutoff weights):\n");
          header = true;
        }
        std::fprintf(stderr, "  %-8s %9zu points%-9s: 8 probes %7.2fM/s, %s %7.2fM/s: %5.2fx (aim >= 0.5)\n",
                     std::string(blend_mode_name(mode)).c_str(), points, suffix.c_str(), *few / 1e6,
                     lattice_probes_label().c_str(), *many / 1e6, *many / *few);
      }
    }
    const auto brute = best_rate(grid_row_name(mode, lattice_probes_label() + "/brute") + " dispatch");
    const auto grid = best_rate(grid_row_name(mode, lattice_probes_label() + "/points:1000000") + " dispatch");
    if (brute && grid) {
      std::fprintf(stderr, "  %-8s every probe visited: %7.4fM/s dispatch; the grid %6.0fx that\n",
                   std::string(blend_mode_name(mode)).c_str(), *brute / 1e6, *grid / *brute);
    }
    // The loop's own cost: llvmpipe reads every record in a loop lane by lane (or, as texels,
    // by gathers), which straight-line code reads once for all lanes.
    const std::string few_row = grid_row_name(mode, "probes:8/points:1000000");
    const auto straight = best_rate(few_row + " dispatch"), looped = best_rate(few_row + "/looped dispatch");
    if (straight && looped && grid) {
      std::fprintf(stderr,
                   "  %-8s 8 probes in the loop %7.2fM/s dispatch, %5.2fx the straight-line passes' time; "
                   "the grid's %s %5.2fx the loop's rate\n",
                   std::string(blend_mode_name(mode)).c_str(), *looped / 1e6, *straight / *looped,
                   lattice_probes_label().c_str(), *grid / *looped);
    }
    const std::string grid_row = grid_row_name(mode, lattice_probes_label() + "/points:1000000");
    const auto texels = best_rate(grid_row + " cpu"), storage = best_rate(grid_row + "/storage cpu");
    if (texels && storage) {
      std::fprintf(stderr, "  %-8s grid read as texels %7.2fM/s cpu, from the storage buffer %7.2fM/s: %5.2fx\n",
                   std::string(blend_mode_name(mode)).c_str(), *texels / 1e6, *storage / 1e6, *texels / *storage);
    }
  }
}

void register_benchmarks() {
  using Function = void (*)(benchmark::State&, std::string, BlendMode, bool);
  const auto add = [](const std::string& backend, Function function, const std::string& label, BlendMode mode,
                      bool every_feature) {
    const std::string name = backend + "/" + label;
    benchmark::RegisterBenchmark(name.c_str(), function, name, mode, every_feature)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()                        // the device's and TBB's threads, not only this one's
        ->ComputeStatistics("max", largest)    // items_per_second: the best run
        ->ComputeStatistics("min", smallest);  // real_time: the best run
  };
  for (const auto& [backend, function] : {std::pair<std::string, Function>{"gpu", gpu_deform}, {"cpu", cpu_deform}}) {
    for (const BlendMode mode : all_blend_modes()) {
      add(backend, function, std::string(blend_mode_name(mode)), mode, false);
    }
    add(backend, function, "lie+all", BlendMode::Lie, true);
  }
  register_grid_benchmarks();
  for (const BlendMode mode : all_blend_modes()) {
    for (const int m : kProbeCounts) {
      const std::string name = "gpu/" + std::string(blend_mode_name(mode)) + "/probes:" + std::to_string(m);
      benchmark::RegisterBenchmark(name.c_str(), gpu_probes, mode, m)->Unit(benchmark::kMillisecond)->UseRealTime();
    }
  }
}

// The default device's start-up, once for the run and in no row: the instance, the device,
// and every pipeline its rows took (compiled, or from the pipeline cache on disk).
void print_startup() {
  auto& holder = device_holder();
  if (!holder || !*holder) return;
  const gpu::GpuStartup startup = holder->value().startup();
  std::fprintf(stderr,
               "\nStart-up of the default device: %.3f s: instance %.3f s, device %.3f s (pipeline cache read "
               "%.4f s), %zu pipelines %.3f s",
               startup.total(), startup.instance, startup.device, startup.pipeline_cache, startup.pipelines_created,
               startup.pipelines);
  if (startup.feedback) std::fprintf(stderr, ", %zu from the cache", startup.pipeline_cache_hits);
  if (startup.cache.file) {
    std::fprintf(stderr, "\n  pipeline cache %s: %s\n", startup.cache.file->string().c_str(),
                 startup.cache.loaded             ? "loaded"
                 : startup.cache.rejected.empty() ? "none yet"
                                                  : "ignored (rejected)");
  } else {
    std::fprintf(stderr, "\n  no pipeline cache folder (PROBEDEFORM_CACHE_DIR, XDG_CACHE_HOME, HOME unset)\n");
  }
}

// The aims against the best rates of this run, on stderr (stdout may be JSON).
void print_summary() {
  std::fprintf(stderr, "\nAims of the Vulkan backend (best of this run, %zu points, %d probes):\n", kPoints, kProbes);
  if (const auto on_gpu = best_rate("gpu/lie"), on_cpu = best_rate("cpu/lie"); on_gpu && on_cpu) {
    std::fprintf(stderr, "  gpu/lie over cpu/lie:         %5.2fx  (aim >= %.0fx)\n", *on_gpu / *on_cpu,
                 kAimSpeedUpOverCpu);
  }
  if (const auto lie = best_rate("gpu/lie"), linear = best_rate("gpu/linear"); lie && linear) {
    std::fprintf(stderr, "  gpu/lie time over gpu/linear: %5.2fx  (aim <= %.0fx)\n", *linear / *lie,
                 kAimLieCostOverLinear);
  }
  if (const auto dispatch = best_rate("gpu/lie dispatch")) {
    std::fprintf(stderr,
                 "  gpu/lie dispatch only:        %5.1fM points/s  (aim >= %.0fM; native C++ "
                 "%.0fM, %.0f%% of it)\n",
                 *dispatch / 1e6, kAimDispatchPointsPerSecond / 1e6, kNativePointsPerSecond / 1e6,
                 100.0 * *dispatch / kNativePointsPerSecond);
  }
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  const int status = probedeform::bench::run_google_benchmarks(argc, argv, probedeform::register_benchmarks);
  if (status != 0) return status;
  probedeform::print_startup();
  probedeform::print_summary();
  probedeform::print_grid_summary();
  for (auto& holder : probedeform::variant_device_holders()) holder.reset();  // before the Vulkan driver unloads
  probedeform::device_holder().reset();
  return 0;
}
