// The native float backend (simd/simd_deformer.hpp) beside the CPU double reference and
// beside the two limits of the machine: 10M points, 8 probes, lie blend,
// inverse weights (power 2, linear normalisation), on 1 and 2 threads (tbb::global_control),
// in points per second (items_per_second).
//
//   build/bench/bench_simd_deform --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//
// On a shared machine read the `_max` rows (best of the repetitions).
//
// Names:
//  - simd/<isa>/threads:<n>: SimdDeformer forced to each ISA this CPU supports;
//  - cpu/threads:<n>: deform_points, the double reference (deform/lie_kernel.cpp);
//  - floor/affine_double/threads:<n>: every point x -> A x + t with one fixed affine map in
//    native float, interleaved doubles in and out like deform_points: the floor of what our
//    API can do (conversion and memory traffic, no blend);
//  - floor/affine_float3/...: the same map, float3 in and float3 out;
//  - roofline/copy_float3/...: a float3 copy, the memory bandwidth (bytes_per_second counts
//    both the read and the write).
// The floors are compiled for AVX-512, AVX2 and baseline (target_clones), the best one
// chosen at load time, as the backend is; off x86-64, once, with the default flags.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <map>
#include <numbers>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "bench_scene.hpp"
#include "deform/grid_order.hpp"
#include "deform/vertex_deformer.hpp"
#include "google_benchmark_main.hpp"
#include "simd/simd_deformer.hpp"
#include "simd/simd_kernel.hpp"
#include "util/cpu_clones.hpp"
#include "util/huge_page_allocator.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {
namespace {

constexpr std::size_t kPoints = 10'000'000;
constexpr int kProbes = 8;
// Points per TBB task of the floors: as the backend's chunks.
constexpr std::size_t kGrain = 4096;

// Seeded random probes and points (bench/bench_scene.hpp), the same for every benchmark.
const bench::Scene& scene() {
  static const bench::Scene s = bench::make_scene(kPoints, kProbes, /*attributes=*/false);
  return s;
}

const DeformFrame& lie_frame() {
  static const DeformFrame frame = bench::make_frame(scene(), BlendMode::Lie);
  return frame;
}

// A fixed affine map, float: a rotation-ish linear part and a translation.
struct FixedMap {
  float a[9] = {0.36f, 0.48f, -0.8f, -0.8f, 0.6f, 0.0f, 0.48f, 0.64f, 0.6f};
  float t[3] = {0.1f, -0.2f, 0.3f};
};

// x -> A x + t, double in, float arithmetic, double out (the deform_points convention).
PROBEDEFORM_CPU_CLONES void affine_double(const FixedMap& m, const double* __restrict in, double* __restrict out,
                                          std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    const float x = static_cast<float>(in[3 * i]), y = static_cast<float>(in[3 * i + 1]),
                z = static_cast<float>(in[3 * i + 2]);
    out[3 * i] = static_cast<double>(m.a[0] * x + m.a[1] * y + m.a[2] * z + m.t[0]);
    out[3 * i + 1] = static_cast<double>(m.a[3] * x + m.a[4] * y + m.a[5] * z + m.t[1]);
    out[3 * i + 2] = static_cast<double>(m.a[6] * x + m.a[7] * y + m.a[8] * z + m.t[2]);
  }
}

PROBEDEFORM_CPU_CLONES void affine_float3(const FixedMap& m, const float* __restrict in, float* __restrict out,
                                          std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    const float x = in[3 * i], y = in[3 * i + 1], z = in[3 * i + 2];
    out[3 * i] = m.a[0] * x + m.a[1] * y + m.a[2] * z + m.t[0];
    out[3 * i + 1] = m.a[3] * x + m.a[4] * y + m.a[5] * z + m.t[1];
    out[3 * i + 2] = m.a[6] * x + m.a[7] * y + m.a[8] * z + m.t[2];
  }
}

PROBEDEFORM_CPU_CLONES void copy_float3(const float* __restrict in, float* __restrict out, std::size_t count) {
  for (std::size_t i = 0; i < 3 * count; ++i) out[i] = in[i];
}

#undef PROBEDEFORM_CPU_CLONES

template <class Body>
void run_parallel(benchmark::State& state, int threads, double bytes_per_point, Body body) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  body(0, kPoints);  // warm-up: pages in the output
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, kPoints, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.size()); });
    benchmark::ClobberMemory();
  }
  const double points = static_cast<double>(state.iterations()) * static_cast<double>(kPoints);
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
  state.SetBytesProcessed(static_cast<std::int64_t>(points * bytes_per_point));
}

void floor_double(benchmark::State& state, int threads) {
  const std::vector<double>& in = scene().rest;
  std::vector<double> out(in.size());
  const FixedMap m;
  run_parallel(state, threads, 48.0, [&](std::size_t first, std::size_t count) {
    affine_double(m, in.data() + 3 * first, out.data() + 3 * first, count);
  });
  benchmark::DoNotOptimize(out.data());
}

void floor_float3(benchmark::State& state, int threads) {
  std::vector<float> in(scene().rest.begin(), scene().rest.end()), out(in.size());
  const FixedMap m;
  run_parallel(state, threads, 24.0, [&](std::size_t first, std::size_t count) {
    affine_float3(m, in.data() + 3 * first, out.data() + 3 * first, count);
  });
  benchmark::DoNotOptimize(out.data());
}

void roofline_copy(benchmark::State& state, int threads) {
  std::vector<float> in(scene().rest.begin(), scene().rest.end()), out(in.size());
  run_parallel(state, threads, 24.0, [&](std::size_t first, std::size_t count) {
    copy_float3(in.data() + 3 * first, out.data() + 3 * first, count);
  });
  benchmark::DoNotOptimize(out.data());
}

// The deformers: the lie blend of the whole cloud per iteration.
void deform_with(benchmark::State& state, int threads, const simd::SimdDeformer* deformer) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  const DeformFrame& frame = lie_frame();
  std::vector<double> out(3 * kPoints);
  const PointBuffers buffers{scene().rest, out, {}, {}, {}};
  for (auto _ : state) {
    if (deformer != nullptr) {
      deformer->deform_points(frame, buffers);
    } else {
      deform_points(frame, buffers);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(kPoints));
}

// --- many probes, bounded reach: lie, cutoff (power 2, linear), 1M points ---
//  - reach/probes:8: 8 probes whose spheres hold every point (brute force: under the grid's
//    32 probes);
//  - reach/probes:16: 16 such probes, as many as reach a 16-point block at 10,000 probes: the
//    kernel's own work there, without the grid's;
//  - reach/probes:10000/grid: a jittered 25 x 20 x 20 lattice, spacing 1, radii in
//    [1.1, 1.4], about 8 probes reaching each point of the lattice's box (the grid), the
//    points in random memory order;
//  - reach/probes:10000/grid/coherent: the same points stored along a Z-order curve;
//    both count block_reach, the probes reaching some point of a block (about 15-16), and
//    block_candidates, the probes its cell lists (about 38);
//  - reach/probes:{32,64,96,128}/{grid,brute}/cpu: 4x4x{2,4,6,8} lattices, the grid's threshold;
//  - reach/velocity/probes:10000/{spheres_still,spheres_moved}/cpu: add_motion_velocity to a
//    next frame whose probes moved a little, their spheres with them or not;
//  - reach/grid_order/threads:1/{fresh,reused}: the 10,000-probe rows' sort of the points
//    alone, into fresh buffers or into the last call's; .../points:10000000/... the same
//    lattice with 10M points.
// Each as /real (wall time, UseRealTime) and /cpu (this thread's CPU time; one thread, so
// all of it): on a shared machine the CPU-time rate is the steadier. Read the ratio of the
// two items_per_second.
constexpr std::size_t kReachPoints = 1'000'000;

struct ReachScene {
  DeformFrame frame;
  HugePageVector<double> rest;
  double in_reach = 0.0;  // probes reaching a point, on average (sampled)
};

WeightConfig cutoff_weights() {
  WeightConfig config;
  config.rotation = config.stretch = config.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  return config;
}

double average_in_reach(const ReachScene& scene) {
  double total = 0.0;
  const std::size_t samples = 2000;
  for (std::size_t s = 0; s < samples; ++s) {
    const std::size_t i = s * (scene.rest.size() / 3 / samples);
    const Vec3 x(scene.rest[3 * i], scene.rest[3 * i + 1], scene.rest[3 * i + 2]);
    for (const WeightProbe& p : scene.frame.weight_probes) total += (x - p.centre).norm() < p.radius ? 1.0 : 0.0;
  }
  return total / static_cast<double>(samples);
}

// `probes` probes whose spheres hold every point (brute force below the grid's threshold).
ReachScene all_in_reach_scene(int probes) {
  ReachScene scene;
  const bench::Scene base = bench::make_scene(kReachPoints, probes, /*attributes=*/false);
  scene.frame = bench::make_frame(base, BlendMode::Lie);
  for (WeightProbe& p : scene.frame.weight_probes) p.radius = 12.0;  // [-2, 2]³ to [-3, 3]³: every point
  scene.frame.weights = cutoff_weights();
  scene.rest.assign(base.rest.begin(), base.rest.end());
  scene.in_reach = average_in_reach(scene);
  return scene;
}

const ReachScene& few_probes_scene() {
  static const ReachScene s = all_in_reach_scene(8);
  return s;
}

// 8 probes turned, stretched along their own axes and moved, as probedeform bench's rig's
// are, their spheres' edges crossing the cloud (about 4 in reach). Such a stretch leaves
// the off-diagonal terms of Y = log S at rounding level (1e-17 down to 1e-35 here): weighted
// and multiplied together in the kernel's exp(Ȳ) they underflow float, and every denormal
// cost Intel cores a microcode assist until the kernel flushed them
// (util/flush_denormals.hpp). With those terms set to exactly 0 the row ran as fast
// unflushed (23.1-23.3 -> 16.7 ms, one thread of a Xeon).
const ReachScene& underflow_probes_scene() {
  static const ReachScene s = [] {
    ReachScene scene = all_in_reach_scene(8);
    RandomGeometry random(bench::kSceneSeed);
    bench::Scene base;
    for (const WeightProbe& w : scene.frame.weight_probes) {
      const Vec3 c = w.centre;
      const Mat3 pose = random.rotation(1.5) * (Vec3::Ones() + random.vector(0.3)).asDiagonal();
      base.probes.push_back(parametrise(make_affine(Mat3::Identity(), c), make_affine(pose, c + random.vector(0.3))));
      base.weight_probes.push_back({w.centre, 3.5, w.strength});
    }
    const WeightConfig weights = scene.frame.weights;
    scene.frame = bench::make_frame(base, BlendMode::Lie);
    scene.frame.weights = weights;
    scene.in_reach = average_in_reach(scene);
    return scene;
  }();
  return s;
}

ReachScene make_lattice_scene(int nx, int ny, int nz, std::size_t points) {
  ReachScene scene;
  RandomGeometry random(bench::kSceneSeed);
  bench::Scene base;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (int k = 0; k < nz; ++k) {
        const Mat4 rest = make_affine(random.rotation(std::numbers::pi) * random.stretch(0.6, 1.6),
                                      Vec3(i, j, k) + random.vector(0.3));
        const Mat3 change = random.rotation(1.5) * random.stretch(0.7, 1.4);
        const Mat4 pose = make_affine(change * linear_part(rest), translation_part(rest) + random.vector(0.5));
        base.probes.push_back(parametrise(rest, pose));
        base.weight_probes.push_back({translation_part(rest), random.uniform(1.1, 1.4), random.uniform(0.5, 1.5)});
      }
    }
  }
  scene.frame = bench::make_frame(base, BlendMode::Lie);
  scene.frame.weights = cutoff_weights();
  scene.rest.resize(3 * points);
  for (std::size_t i = 0; i < points; ++i) {
    scene.rest[3 * i] = random.uniform(0.0, nx - 1.0);
    scene.rest[3 * i + 1] = random.uniform(0.0, ny - 1.0);
    scene.rest[3 * i + 2] = random.uniform(0.0, nz - 1.0);
  }
  scene.in_reach = average_in_reach(scene);
  return scene;
}

const ReachScene& lattice_scene() {
  static const ReachScene s = make_lattice_scene(25, 20, 20, kReachPoints);
  return s;
}

// The same lattice, ten times denser: where the sort's writes no longer stay in the cache.
constexpr std::size_t kDenseReachPoints = 10'000'000;
const ReachScene& dense_lattice_scene() {
  static const ReachScene s = make_lattice_scene(25, 20, 20, kDenseReachPoints);
  return s;
}

// The grid's threshold: small lattices (32 to 128 probes, ~7 in reach), grid or brute force;
// 4 x 4 x `Layers` probes.
template <int Layers>
const ReachScene* small_lattice() {
  static const ReachScene s = make_lattice_scene(4, 4, Layers, kReachPoints);
  return &s;
}

// The same probes and points, the points stored along a Z-order curve (2^7 steps an axis
// over the box), as a mesh's vertices roughly are: grid order then walks memory nearly in
// order, where the random order above makes every block's loads and stores cache misses.
const ReachScene& coherent_lattice_scene() {
  static const ReachScene s = [] {
    ReachScene scene = lattice_scene();
    const std::size_t n = scene.rest.size() / 3;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> keyed(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t key = 0;
      for (int a = 0; a < 3; ++a) {
        const auto k = static_cast<std::uint32_t>(std::clamp(scene.rest[3 * i + a] / 25.0 * 128.0, 0.0, 127.0));
        for (int bit = 0; bit < 7; ++bit) key |= ((k >> bit) & 1u) << (3 * bit + a);
      }
      keyed[i] = {key, static_cast<std::uint32_t>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    HugePageVector<double> sorted(scene.rest.size());
    for (std::size_t j = 0; j < n; ++j) {
      for (int a = 0; a < 3; ++a) sorted[3 * j + a] = scene.rest[3 * keyed[j].second + a];
    }
    scene.rest = std::move(sorted);
    return scene;
  }();
  return s;
}

// Per block of the simd deformer's (up to kBlock consecutive points of grid order, cut where
// a cell ends; one vector with AVX-512), exact in double: the probes reaching some point of
// it (the kernel's work after its per-vector filter, against 8 a point), and the candidates
// it filters (its cell's list).
struct BlockReach {
  double reaching = 0.0;
  double candidates = 0.0;
};

BlockReach block_reach(const ReachScene& scene) {
  const double factor = reach_factor(scene.frame.weights).value();
  const ProbeGrid grid(scene.frame.weight_probes, factor);
  const PointGridOrder order = point_grid_order(grid, scene.rest, true);
  const std::size_t n = order.order.size();
  std::vector<std::uint32_t> merged, buffer;
  BlockReach sums;
  std::size_t blocks = 0;
  for (std::size_t first = 0, count = 0; first < n; first += count, ++blocks) {
    count = std::min(simd::detail::kBlock, n - first);
    while (order.cell[first + count - 1] != order.cell[first]) --count;
    const auto candidates = grid.union_of_cells(std::span(order.cell).subspan(first, count), merged, buffer);
    sums.candidates += static_cast<double>(candidates.size());
    for (const std::uint32_t i : candidates) {
      const WeightProbe& p = scene.frame.weight_probes[i];
      const double reach = factor * p.radius;
      bool reaches = false;
      for (std::size_t l = first; l < first + count && !reaches; ++l) {
        const double* x = scene.rest.data() + 3 * static_cast<std::size_t>(order.order[l]);
        reaches = (Vec3(x[0], x[1], x[2]) - p.centre).squaredNorm() < reach * reach;
      }
      sums.reaching += reaches ? 1.0 : 0.0;
    }
  }
  return {sums.reaching / static_cast<double>(blocks), sums.candidates / static_cast<double>(blocks)};
}

// The scene's points in reversed memory order: the same cloud, so the same kernel work,
// with every point's key changed, so a deformer sorts again.
const HugePageVector<double>& reversed_rest(const ReachScene& scene) {
  static std::map<const ReachScene*, HugePageVector<double>> reversed;  // once a scene
  HugePageVector<double>& r = reversed[&scene];
  if (r.empty()) {
    const std::size_t n = scene.rest.size() / 3;
    r.resize(scene.rest.size());
    for (std::size_t i = 0; i < n; ++i) std::copy_n(scene.rest.data() + 3 * (n - 1 - i), 3, r.data() + 3 * i);
  }
  return r;
}

// Frames of one cloud (`changing` false: the grid order stands from call to call), or of a
// cloud whose points change every frame (true: the scene's points and their reversal in
// turn, so that every call sorts).
void deform_reach(benchmark::State& state, const ReachScene* (*scene_of)(), const simd::SimdDeformer* deformer,
                  bool changing) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  const ReachScene& scene = *scene_of();
  HugePageVector<double> out(scene.rest.size());
  const PointBuffers buffers{scene.rest, out, {}, {}, {}};
  const PointBuffers reversed{changing ? reversed_rest(scene) : scene.rest, out, {}, {}, {}};
  deformer->deform_points(scene.frame, buffers);  // warm-up: pages in the output
  bool odd = false;
  for (auto _ : state) {
    deformer->deform_points(scene.frame, odd ? reversed : buffers);
    odd = !odd;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(scene.rest.size() / 3));
  state.counters["in_reach"] = scene.in_reach;
  state.counters["probes"] = static_cast<double>(scene.frame.probes.size());
  if (scene.frame.probes.size() >= 10000) {
    static std::map<const ReachScene*, BlockReach> counted;  // once a scene: a second or so
    if (!counted.contains(&scene)) counted[&scene] = block_reach(scene);
    const BlockReach reach = counted[&scene];
    state.counters["block_reach"] = reach.reaching;
    state.counters["block_candidates"] = reach.candidates;
  }
}

// --velocity-from-motion on the lattice scene: the next frame's probes moved a little,
// their spheres with them (two grids) or not (one grid).
void velocity_reach(benchmark::State& state, bool spheres_move, const simd::SimdDeformer* deformer) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  const ReachScene& scene = lattice_scene();
  DeformFrame after = scene.frame;
  for (BlendProbe& p : after.probes) p.parameters.displacement += Vec3(0.01, -0.02, 0.005);
  if (spheres_move) {
    for (WeightProbe& p : after.weight_probes) p.centre += Vec3(0.05, 0.0, -0.03);
  }
  HugePageVector<double> velocity(scene.rest.size(), 0.0);
  for (auto _ : state) {
    deformer->add_motion_velocity(scene.frame, after, 24.0, scene.rest, {}, velocity);
    benchmark::DoNotOptimize(velocity.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(kReachPoints));
}

// The grid order alone (deform/grid_order.hpp) of the lattice scene's points, with cells,
// as the simd path sorts them:
//  - fresh: into fresh buffers every call;
//  - reused: into the last call's buffers, the points changing every call (the scene's and
//    their reversal in turn), so that every call sorts: the simd and Vulkan deformers on a
//    cache whose points move (the CPU one sorts afresh);
//  - same_points: into the last call's buffers, the same points: the keys computed and
//    found unchanged, no sort: those deformers on one cloud, frame after frame.
enum class OrderBuffers { Fresh, Reused, SamePoints };

void grid_order(benchmark::State& state, const ReachScene& (*scene_of)(), OrderBuffers buffers) {
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  const ReachScene& scene = scene_of();
  const ProbeGrid grid(scene.frame.weight_probes, reach_factor(scene.frame.weights).value());
  const HugePageVector<double>& other = buffers == OrderBuffers::Reused ? reversed_rest(scene) : scene.rest;
  PointGridOrder kept;
  point_grid_order(grid, other, true, kept);
  bool odd = false;
  for (auto _ : state) {
    if (buffers == OrderBuffers::Fresh) {
      const PointGridOrder fresh = point_grid_order(grid, scene.rest, true);
      benchmark::DoNotOptimize(fresh.order.data());
    } else {
      point_grid_order(grid, odd ? other : scene.rest, true, kept);
      odd = !odd;
      benchmark::DoNotOptimize(kept.order.data());
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(scene.rest.size() / 3));
}

const ReachScene* few_probes() { return &few_probes_scene(); }
const ReachScene* underflow_probes() { return &underflow_probes_scene(); }
// As many probes as reach a 16-point block of the lattice (block_reach), every one at every
// point: the kernel's work per vector at 10,000 probes, without the grid.
const ReachScene* block_reach_probes() {
  static const ReachScene s = all_in_reach_scene(16);
  return &s;
}
const ReachScene* lattice() { return &lattice_scene(); }
const ReachScene* coherent_lattice() { return &coherent_lattice_scene(); }
const ReachScene* dense_lattice() { return &dense_lattice_scene(); }

double largest(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double smallest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

template <class... Args>
void add(const std::string& name, Args&&... args) {
  benchmark::RegisterBenchmark(name.c_str(), std::forward<Args>(args)...)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()                        // the TBB workers' time, not only this thread's
      ->ComputeStatistics("max", largest)    // items_per_second: the best run
      ->ComputeStatistics("min", smallest);  // real_time: the best run
}

void register_benchmarks() {
  static std::vector<simd::SimdDeformer> deformers;
  deformers.reserve(3);
  for (simd::Isa isa : simd::detail::supported_isas()) deformers.emplace_back(isa);
  const simd::SimdDeformer& best = deformers.back();
  const std::string prefix = "reach/simd/" + std::string(simd::isa_name(best.isa())) + "/threads:1";
  static std::vector<simd::SimdDeformer> searches = {{best.isa(), detail::ProbeSearch::Grid},
                                                     {best.isa(), detail::ProbeSearch::BruteForce}};
  for (const auto& [name, scene] :
       {std::pair{"/probes:32", &small_lattice<2>}, std::pair{"/probes:64", &small_lattice<4>},
        std::pair{"/probes:96", &small_lattice<6>}, std::pair{"/probes:128", &small_lattice<8>}}) {
    for (std::size_t k = 0; k < searches.size(); ++k) {
      benchmark::RegisterBenchmark((prefix + name + (k == 0 ? "/grid" : "/brute") + "/cpu").c_str(), deform_reach,
                                   scene, &searches[k], false)
          ->Unit(benchmark::kMillisecond)
          ->ComputeStatistics("max", largest)
          ->ComputeStatistics("min", smallest);
    }
  }
  for (const bool real : {true, false}) {
    for (const auto& [name, scene, changing] :
         {std::tuple{"/probes:8", &few_probes, false}, std::tuple{"/probes:8/underflow", &underflow_probes, false},
          std::tuple{"/probes:16", &block_reach_probes, false}, std::tuple{"/probes:10000/grid", &lattice, false},
          std::tuple{"/probes:10000/grid/changing", &lattice, true},
          std::tuple{"/probes:10000/grid/coherent", &coherent_lattice, false},
          std::tuple{"/probes:10000/grid/coherent/changing", &coherent_lattice, true},
          std::tuple{"/probes:10000/grid/points:10000000", &dense_lattice, false}}) {
      auto* b = benchmark::RegisterBenchmark((prefix + name + (real ? "/real" : "/cpu")).c_str(), deform_reach, scene,
                                             &best, changing)
                    ->Unit(benchmark::kMillisecond)
                    ->ComputeStatistics("max", largest)
                    ->ComputeStatistics("min", smallest);
      if (real) b->UseRealTime();
    }
  }
  for (const bool spheres_move : {false, true}) {
    benchmark::RegisterBenchmark(
        (prefix + "/velocity/probes:10000/" + (spheres_move ? "spheres_moved" : "spheres_still") + "/cpu").c_str(),
        velocity_reach, spheres_move, &best)
        ->Unit(benchmark::kMillisecond)
        ->ComputeStatistics("max", largest)
        ->ComputeStatistics("min", smallest);
  }
  for (const auto& [points, scene] :
       {std::pair{"", &lattice_scene}, std::pair{"/points:10000000", &dense_lattice_scene}}) {
    for (const auto& [name, buffers] :
         {std::pair{"/fresh", OrderBuffers::Fresh}, std::pair{"/reused", OrderBuffers::Reused},
          std::pair{"/same_points", OrderBuffers::SamePoints}}) {
      benchmark::RegisterBenchmark((std::string("reach/grid_order/threads:1") + points + name).c_str(), grid_order,
                                   scene, buffers)
          ->Unit(benchmark::kMillisecond)
          ->ComputeStatistics("max", largest)
          ->ComputeStatistics("min", smallest);
    }
  }
  for (const int threads : {1, 2}) {
    const std::string suffix = "/threads:" + std::to_string(threads);
    for (const simd::SimdDeformer& d : deformers) {
      add("simd/" + std::string(simd::isa_name(d.isa())) + suffix, deform_with, threads, &d);
    }
    add("cpu" + suffix, deform_with, threads, static_cast<const simd::SimdDeformer*>(nullptr));
    add("floor/affine_double" + suffix, floor_double, threads);
    add("floor/affine_float3" + suffix, floor_float3, threads);
    add("roofline/copy_float3" + suffix, roofline_copy, threads);
  }
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  return probedeform::bench::run_google_benchmarks(argc, argv, probedeform::register_benchmarks);
}
