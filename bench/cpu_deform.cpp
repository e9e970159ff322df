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
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "deform/vertex_deformer.hpp"
#include "math/blend.hpp"
#include "math/probe.hpp"

namespace probedeform {
namespace {

constexpr std::size_t kPoints = 1'000'000;
constexpr int kProbes = 8;
constexpr unsigned kSeed = 2014;  // Kaji & Liu

// Seeded random probes and points, the same for every benchmark and every run.
class SceneRandom {
 public:
  explicit SceneRandom(unsigned seed) : engine_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  Vec3 vector(double scale) {
    return {uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale)};
  }
  Vec3 unit_vector() {
    Vec3 v;
    do v = vector(1.0); while (v.norm() < 0.1 || v.norm() > 1.0);
    return v.normalized();
  }
  Mat3 rotation(double max_angle) {
    return Eigen::AngleAxisd(uniform(0.0, max_angle), unit_vector()).toRotationMatrix();
  }
  // Symmetric positive definite with eigenvalues in [lo, hi].
  Mat3 stretch(double lo, double hi) {
    const Mat3 q = rotation(std::numbers::pi);
    const Vec3 d(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi));
    return q * d.asDiagonal() * q.transpose();
  }

 private:
  std::mt19937 engine_;
};

struct Scene {
  std::vector<ProbeParameters> probes;
  std::vector<WeightProbe> weight_probes;
  std::vector<double> rest, mask, vectors, normals;
};

// Probes spread over [-2, 2]³, posed by turns of up to 1.5 rad (below π, so that every mode,
// log3, log4 and se3 included, can represent them) and mild stretches; points in [-3, 3]³.
Scene make_scene() {
  SceneRandom random(kSeed);
  Scene scene;
  for (int i = 0; i < kProbes; ++i) {
    const Mat4 rest = make_affine(random.rotation(std::numbers::pi) * random.stretch(0.6, 1.6),
                                  random.vector(2.0));
    const Mat3 change = random.rotation(1.5) * random.stretch(0.7, 1.4);
    const Mat4 pose =
        make_affine(change * linear_part(rest), translation_part(rest) + random.vector(0.5));
    scene.probes.push_back(parametrise(rest, pose));
    scene.weight_probes.push_back(
        {translation_part(rest), random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  scene.rest.resize(3 * kPoints);
  for (double& v : scene.rest) v = random.uniform(-3.0, 3.0);
  scene.mask.resize(kPoints);
  for (double& m : scene.mask) m = random.uniform(0.0, 1.0);
  scene.vectors.resize(3 * kPoints);
  scene.normals.resize(3 * kPoints);
  for (std::size_t i = 0; i < kPoints; ++i) {
    const Vec3 v = random.unit_vector();
    for (int k = 0; k < 3; ++k) scene.vectors[3 * i + k] = scene.normals[3 * i + k] = v[k];
  }
  return scene;
}

const Scene& scene() {
  static const Scene s = make_scene();
  return s;
}

DeformFrame make_frame(BlendMode mode) {
  DeformFrame frame;
  frame.blend = mode;
  for (const ProbeParameters& p : scene().probes) {
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
  }
  frame.weight_probes = scene().weight_probes;
  return frame;
}

// CPU time of every thread of this process, in seconds.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void deform(benchmark::State& state, BlendMode mode, int threads, bool every_feature) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(threads));
  const DeformFrame frame = make_frame(mode);
  const Scene& s = scene();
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
          ->UseRealTime()  // the TBB workers' time, not only this thread's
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
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  probedeform::register_benchmarks();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
