// Throughput of the CPU vertex deformer, deform_points: 1M points, 8 probes, every blend
// mode, on 1 and 2 threads (tbb::global_control), in points per second (items_per_second).
//
//   build-perf/bench/bench_cpu_deform --benchmark_repetitions=5
//                                     --benchmark_report_aggregates_only=true
//
// On a shared machine read the `_max` rows (best of the repetitions): other workers only
// ever slow a run down. items_per_second is points per wall-clock second;
// points_per_cpu_second divides by the CPU time of the whole process (every TBB thread),
// so it is the throughput per core even when the cores are shared. The weights are the
// rig's defaults: inverse falloff, power 2, linear normalisation.
//
// Names: deform_points/<mode>/threads:<n>; deform_points/lie+all/... adds a mask, one
// vector attribute and one normal attribute, the deformer's every per-point feature.
#include <algorithm>
#include <cstddef>
#include <ctime>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "bench_scene.hpp"
#include "deform/vertex_deformer.hpp"
#include "google_benchmark_main.hpp"
#include "math/blend.hpp"
#include "math/probe.hpp"

namespace probedeform {
namespace {

constexpr std::size_t kPoints = 1'000'000;
constexpr int kProbes = 8;

// Seeded random probes and points (bench/bench_scene.hpp), the same for every benchmark.
const bench::Scene& scene() {
  static const bench::Scene s = bench::make_scene(kPoints, kProbes, /*attributes=*/true);
  return s;
}

// CPU time of every thread of this process, in seconds.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void deform(benchmark::State& state, BlendMode mode, int threads, bool every_feature) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  const DeformFrame frame = bench::make_frame(scene(), mode);
  const bench::Scene& s = scene();
  std::vector<double> out(3 * kPoints);
  std::vector<double> vectors, normals;
  PointBuffers buffers{s.rest, out, {}, {}, {}};
  if (every_feature) {
    buffers.mask = s.mask;
    buffers.vectors = {vectors};
    buffers.normals = {normals};
  }
  double cpu_seconds = 0.0;
  for (auto _ : state) {
    if (every_feature) {
      // Vectors and normals are deformed in place: start each run from the same ones.
      state.PauseTiming();
      vectors = s.vectors;
      normals = s.normals;
      buffers.vectors = {vectors};
      buffers.normals = {normals};
      state.ResumeTiming();
    }
    const double cpu_start = process_cpu_seconds();
    deform_points(frame, buffers);
    cpu_seconds += process_cpu_seconds() - cpu_start;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double points = static_cast<double>(state.iterations()) * static_cast<double>(kPoints);
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
  state.counters["points_per_cpu_second"] = points / cpu_seconds;
}

double largest(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double smallest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

void register_benchmarks() {
  for (const int threads : {1, 2}) {
    const auto add = [threads](const std::string& label, BlendMode mode, bool every_feature) {
      const std::string name = "deform_points/" + label + "/threads:" + std::to_string(threads);
      benchmark::RegisterBenchmark(name.c_str(), deform, mode, threads, every_feature)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()                        // the TBB workers' time, not only this thread's
          ->ComputeStatistics("max", largest)    // items_per_second: the best run
          ->ComputeStatistics("min", smallest);  // real_time: the best run
    };
    for (const BlendMode mode : all_blend_modes()) {
      add(std::string(blend_mode_name(mode)), mode, false);
    }
    add("lie+all", BlendMode::Lie, true);
  }
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  return probedeform::bench::run_google_benchmarks(argc, argv, probedeform::register_benchmarks);
}
