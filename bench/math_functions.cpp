// Nanoseconds per call of every public function of src/math, the per-point weights of each
// falloff, and the CPU deformer end to end per blend mode.
//
//   cmake --build build-perf --target bench_math
//   build-perf/bench/bench_math                       (about 25 s on 2 cores)
//   build-perf/bench/bench_math --benchmark_filter='blend/|point_weights/'
//
// Every row runs for at least 0.1 s (kDefaultMinTime) unless --benchmark_min_time says
// otherwise. Time is wall clock; on a shared machine read CPU, this thread's time. Rows
// (per call unless said otherwise):
//   so3/, se3/, sym3/, matrix_function/, polar/, probe/, dual_quaternion/: one call each;
//   prepare_blend_probe/<mode>: one probe's per-frame precompute;
//   blend/<mode>/probes:<M>: blend() at one point, M probes, that point's weights;
//   lanes/<kernel>/<double|Lanes>: the closed forms shared with the lie kernel
//     (math/so3_closed_form.hpp, math/sym3_closed_form.hpp, math/lie_compose.hpp), on one
//     double or on one block of kLanes points; items_per_second counts points, so the two
//     rows compare per point;
//   point_weights/<falloff>/probes:<M>: one point's weights (linear normalisation, power 2,
//     the default curve);
//   deform_points/<mode>/probes:<M>: kDeformPoints points end to end (weights, blend,
//     writing), every core TBB is given, in points per wall-clock second (items_per_second);
//   many_probes/<mode>/<brute|grid>/probes:<M>, many_probes/grid_build/probes:<M>: the
//     probe grid, cutoff weights, about 8 probes reaching each point
//     (see register_many_probes).
//
// Inputs are seeded (bench/bench_scene.hpp): probes posed by turns of up to 1.5 rad and mild
// stretches (every mode can represent them), points in [-3, 3]³, weights those of the rig's
// defaults (inverse falloff, power 2, linear normalisation) at random points. Each one-call
// row cycles through kInputs different inputs so that branches see varied data.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_scene.hpp"
#include "deform/vertex_deformer.hpp"
#include "google_benchmark_main.hpp"
#include "math/blend.hpp"
#include "math/dual_quaternion.hpp"
#include "math/lanes.hpp"
#include "math/lie_compose.hpp"
#include "math/matrix_function.hpp"
#include "math/polar.hpp"
#include "math/probe.hpp"
#include "math/se3.hpp"
#include "math/so3.hpp"
#include "math/so3_closed_form.hpp"
#include "math/sym3.hpp"
#include "math/sym3_closed_form.hpp"
#include "math/types.hpp"
#include "weights/point_weights.hpp"
#include "weights/probe_grid.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {
namespace {

// Distinct inputs each one-call row cycles through: varied enough that no branch predictor
// learns one input, few enough (a few tens of kB) to stay in L1/L2, so the rows time the
// arithmetic rather than memory.
constexpr std::size_t kInputs = 256;
// Weight vectors (one per random point) a blend/ or point_weights/ row cycles through.
constexpr std::size_t kWeightPoints = 16;
// The default --benchmark_min_time, in seconds (the library's own is 0.5): the one-call
// rows reach millions of iterations in it, and the whole program then takes well under a
// minute on 2 cores. A --benchmark_min_time on the command line comes later and wins.
constexpr const char* kDefaultMinTime = "--benchmark_min_time=0.1";
constexpr std::array<int, 4> kProbeCounts = {1, 8, 64, 512};
// Enough points for TBB to spread over the cores; few enough that 512 probes in the slowest
// mode take well under a second per deform.
constexpr std::size_t kDeformPoints = 100'000;

// The seeded inputs of the one-call rows, kInputs of each.
struct MathInputs {
  std::vector<Vec3> omegas;                   // rotation vectors, angles in [0, 3] rad
  std::vector<Vec3> omega_nears;              // omega plus one full turn about its axis
  std::vector<Mat3> rotations;                // exp_so3(omega)
  std::vector<Vec3> translations;             // in [-2, 2]³
  std::vector<Twist> twists;                  // (omega, u in [-1, 1]³)
  std::vector<Mat3> symmetrics;               // S - I, S SPD with eigenvalues in [0.6, 1.6]
  std::vector<Mat3> stretches;                // SPD, eigenvalues in [0.6, 1.6]
  std::vector<Mat3> generals3;                // [ω]x + Y, |ω| <= 1.5: a log Â as log3 exponentiates
  std::vector<Mat4> generals4;                // the same with a translation column, last row 0
  std::vector<Mat3> linears;                  // Â = R S, turns up to 1.5 rad: what polar and log3 see
  std::vector<Mat4> affines;                  // A = [Â, t]
  std::vector<std::pair<Mat4, Mat4>> frames;  // (rest, pose), as bench_scene.hpp poses them
  std::vector<ProbeParameters> parameters;    // parametrise(rest, pose)
  std::vector<Vec3> parameter_nears;          // their ω plus one full turn about its axis
  std::vector<Quaternion> quaternions;        // of `rotations`
  std::vector<DualQuaternion> motions;        // (quaternion, translation)
};

MathInputs make_math_inputs() {
  RandomGeometry random(bench::kSceneSeed);
  MathInputs in;
  for (std::size_t i = 0; i < kInputs; ++i) {
    const Vec3 axis = random.unit_vector();
    const Vec3 omega = random.uniform(0.0, 3.0) * axis;
    in.omegas.push_back(omega);
    in.omega_nears.push_back(omega + 2.0 * std::numbers::pi * axis);
    in.rotations.push_back(exp_so3(omega));
    in.translations.push_back(random.vector(2.0));
    in.twists.push_back({omega, random.vector(1.0)});
    in.symmetrics.push_back(random.stretch(0.6, 1.6) - Mat3::Identity());
    in.stretches.push_back(random.stretch(0.6, 1.6));
    in.generals3.push_back(skew(random.uniform(0.0, 1.5) * random.unit_vector()) + in.symmetrics.back());
    Mat4 general4 = Mat4::Zero();
    general4.topLeftCorner<3, 3>() = in.generals3.back();
    general4.topRightCorner<3, 1>() = random.vector(1.0);
    in.generals4.push_back(general4);
    in.linears.push_back(random.rotation(1.5) * random.stretch(0.6, 1.6));
    in.affines.push_back(make_affine(in.linears.back(), random.vector(2.0)));
    const Mat4 rest = make_affine(random.rotation(std::numbers::pi) * random.stretch(0.6, 1.6), random.vector(2.0));
    const Mat3 change = random.rotation(1.5) * random.stretch(0.7, 1.4);
    const Mat4 pose = make_affine(change * linear_part(rest), translation_part(rest) + random.vector(0.5));
    in.frames.emplace_back(rest, pose);
    in.parameters.push_back(parametrise(rest, pose));
    const Vec3 principal = in.parameters.back().omega;
    in.parameter_nears.push_back(principal + 2.0 * std::numbers::pi * principal.normalized());
    in.quaternions.emplace_back(in.rotations.back());
    in.motions.push_back(make_dual_quat(in.quaternions.back(), in.translations.back()));
  }
  return in;
}

const MathInputs& inputs() {
  static const MathInputs in = make_math_inputs();
  return in;
}

// A one-call row: f(input) for each input of `values` in turn, its result kept.
template <class Input, class F>
void add_call(const std::string& name, const std::vector<Input>& values, F f) {
  benchmark::RegisterBenchmark(name.c_str(), [&values, f](benchmark::State& state) {
    std::size_t i = 0;
    for (auto _ : state) {
      auto result = f(values[i]);
      benchmark::DoNotOptimize(result);
      if (++i == values.size()) i = 0;
    }
  });
}

// The same with two inputs of the same index.
template <class A, class B, class F>
void add_call2(const std::string& name, const std::vector<A>& a, const std::vector<B>& b, F f) {
  benchmark::RegisterBenchmark(name.c_str(), [&a, &b, f](benchmark::State& state) {
    std::size_t i = 0;
    for (auto _ : state) {
      auto result = f(a[i], b[i]);
      benchmark::DoNotOptimize(result);
      if (++i == a.size()) i = 0;
    }
  });
}

void register_math_functions() {
  const MathInputs& in = inputs();

  add_call("so3/skew", in.omegas, [](const Vec3& w) { return skew(w); });
  add_call("so3/exp_so3", in.omegas, [](const Vec3& w) { return exp_so3(w); });
  add_call("so3/log_so3", in.rotations, [](const Mat3& r) { return log_so3(r); });
  add_call2("so3/log_so3_near", in.rotations, in.omega_nears,
            [](const Mat3& r, const Vec3& near) { return log_so3_near(r, near); });

  add_call("se3/exp_se3", in.twists, [](const Twist& xi) { return exp_se3(xi); });
  add_call2("se3/log_se3", in.omegas, in.translations, [](const Vec3& w, const Vec3& t) { return log_se3(w, t); });

  add_call("sym3/eigenvalues_sym", in.symmetrics, [](const Mat3& y) { return eigenvalues_sym(y); });
  add_call("sym3/exp_sym", in.symmetrics, [](const Mat3& y) { return exp_sym(y); });
  add_call("sym3/log_sym", in.stretches, [](const Mat3& s) { return log_sym(s); });

  add_call("matrix_function/exp_matrix/3x3", in.generals3, [](const Mat3& m) { return exp_matrix(m); });
  add_call("matrix_function/exp_matrix/4x4", in.generals4, [](const Mat4& m) { return exp_matrix(m); });
  add_call("matrix_function/log_matrix/3x3", in.linears, [](const Mat3& m) { return log_matrix(m); });
  add_call("matrix_function/log_matrix/4x4", in.affines, [](const Mat4& m) { return log_matrix(m); });

  add_call("polar/polar_decompose", in.linears, [](const Mat3& a) { return polar_decompose(a); });

  using Frames = std::pair<Mat4, Mat4>;
  add_call("probe/probe_transform", in.frames, [](const Frames& f) { return probe_transform(f.first, f.second); });
  add_call("probe/parametrise", in.frames, [](const Frames& f) { return parametrise(f.first, f.second); });
  // A stated branch, the principal ω plus a full turn (what a rig's 720° keys give).
  add_call2("probe/parametrise/near", in.frames, in.parameter_nears,
            [](const Frames& f, const Vec3& near) { return parametrise(f.first, f.second, near); });
  add_call("probe/compose", in.parameters, [](const ProbeParameters& p) { return compose(p); });

  add_call2("dual_quaternion/make_dual_quat", in.quaternions, in.translations,
            [](const Quaternion& q, const Vec3& t) { return make_dual_quat(q, t); });
  add_call2("dual_quaternion/add_scaled/dual", in.motions, in.motions,
            [](const DualQuaternion& a, const DualQuaternion& b) {
              DualQuaternion sum = a;
              return add_scaled(sum, 0.25, b);
            });
  add_call("dual_quaternion/rigid_motion", in.motions, [](const DualQuaternion& q) { return rigid_motion(q); });
  add_call2("dual_quaternion/dot", in.quaternions, in.quaternions,
            [](const Quaternion& a, const Quaternion& b) { return dot(a, b); });
  add_call2("dual_quaternion/add_scaled/quaternion", in.quaternions, in.quaternions,
            [](const Quaternion& a, const Quaternion& b) {
              Quaternion sum = a;
              return add_scaled(sum, 0.25, b);
            });
  add_call("dual_quaternion/normalised_or_identity", in.quaternions,
           [](const Quaternion& q) { return normalised_or_identity(Quaternion(0.5 * q.coeffs())); });

  for (const BlendMode mode : all_blend_modes()) {
    add_call("prepare_blend_probe/" + std::string(blend_mode_name(mode)), in.parameters,
             [mode](const ProbeParameters& p) { return prepare_blend_probe(mode, p, "p"); });
  }
}

// ---- blend() and the weights, at 1, 8, 64 and 512 probes.

// kWeightPoints random points in [-3, 3]³, drawn after the scene's probes.
std::vector<Vec3> weight_points(unsigned seed) {
  RandomGeometry random(seed);
  std::vector<Vec3> points;
  for (std::size_t i = 0; i < kWeightPoints; ++i) points.push_back(random.vector(3.0));
  return points;
}

// The rig's default weights (inverse, power 2, linear) of `probes` at each point, one
// vector of probes.size() after another.
std::vector<double> default_weights(const std::vector<WeightProbe>& probes, const std::vector<Vec3>& points) {
  const WeightSettings settings;
  const std::size_t n = probes.size();
  std::vector<double> scratch(n), weights(n * points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    point_weights(settings, probes, points[k], 1.0, scratch, std::span<double>(weights).subspan(k * n, n));
  }
  return weights;
}

void time_blend(benchmark::State& state, BlendMode mode, int probe_count) {
  const bench::Scene scene = bench::make_scene(0, probe_count, false);
  std::vector<BlendProbe> probes;
  for (const ProbeParameters& p : scene.probes) probes.push_back(prepare_blend_probe(mode, p, "p"));
  const std::vector<double> weights = default_weights(scene.weight_probes, weight_points(bench::kSceneSeed + 1));
  const auto n = static_cast<std::size_t>(probe_count);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::span<const double> w = std::span<const double>(weights).subspan(k * n, n);
    Affine result = blend(mode, probes, {w, w, w});
    benchmark::DoNotOptimize(result);
    if (++k == kWeightPoints) k = 0;
  }
}

void time_point_weights(benchmark::State& state, Falloff falloff, int probe_count) {
  const bench::Scene scene = bench::make_scene(0, probe_count, false);
  const std::vector<Vec3> points = weight_points(bench::kSceneSeed + 1);
  WeightSettings settings;
  settings.falloff = falloff;
  const auto n = static_cast<std::size_t>(probe_count);
  std::vector<double> scratch(n), out(n);
  std::size_t k = 0;
  for (auto _ : state) {
    point_weights(settings, scene.weight_probes, points[k], 1.0, scratch, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    if (++k == kWeightPoints) k = 0;
  }
}

void time_deform_points(benchmark::State& state, BlendMode mode, int probe_count) {
  const bench::Scene scene = bench::make_scene(kDeformPoints, probe_count, false);
  const DeformFrame frame = bench::make_frame(scene, mode);
  std::vector<double> out(3 * kDeformPoints);
  const PointBuffers buffers{scene.rest, out, {}, {}, {}};
  for (auto _ : state) {
    deform_points(frame, buffers);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(kDeformPoints));
}

std::string probes_suffix(int probe_count) { return "/probes:" + std::to_string(probe_count); }

void register_probe_counts() {
  for (const BlendMode mode : all_blend_modes()) {
    for (const int m : kProbeCounts) {
      const std::string name = "blend/" + std::string(blend_mode_name(mode)) + probes_suffix(m);
      benchmark::RegisterBenchmark(name.c_str(), time_blend, mode, m);
    }
  }
  for (const Falloff falloff : {Falloff::Inverse, Falloff::Cutoff, Falloff::Curve}) {
    for (const int m : kProbeCounts) {
      const std::string name = "point_weights/" + std::string(falloff_name(falloff)) + probes_suffix(m);
      benchmark::RegisterBenchmark(name.c_str(), time_point_weights, falloff, m);
    }
  }
  for (const BlendMode mode : all_blend_modes()) {
    for (const int m : kProbeCounts) {
      const std::string name = "deform_points/" + std::string(blend_mode_name(mode)) + probes_suffix(m);
      benchmark::RegisterBenchmark(name.c_str(), time_deform_points, mode, m)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();  // the TBB workers' time, not only this thread's
    }
  }
}

// ---- Many probes: brute force against the probe grid.

// A rig of `probe_count` probes whose spheres each reach about kProbesInReach of the
// points: a jittered lattice of unit spacing, radius so that a sphere holds
// kProbesInReach lattice cells, the points in the lattice's interior (one radius in from
// its faces, where every point sees a whole neighbourhood). For 8 probes or fewer, the
// probes sit on a unit cube and reach every point (radius 10, points in the cube).
constexpr double kProbesInReach = 8.0;
constexpr std::size_t kManyProbePoints = 200'000;

struct ManyProbeScene {
  DeformFrame frame;
  std::vector<double> rest;
};

ManyProbeScene make_many_probe_scene(BlendMode mode, int probe_count, std::size_t points) {
  RandomGeometry random(bench::kSceneSeed);
  ManyProbeScene scene;
  scene.frame.blend = mode;
  WeightSettings cutoff;
  cutoff.falloff = Falloff::Cutoff;
  scene.frame.weights.rotation = scene.frame.weights.stretch = scene.frame.weights.translation = cutoff;
  const int side = std::max(2, static_cast<int>(std::ceil(std::cbrt(probe_count))));
  const bool all_reach = probe_count <= 8;
  const double radius = all_reach ? 10.0 : std::cbrt(kProbesInReach * 3.0 / (4.0 * std::numbers::pi));
  for (int i = 0; i < probe_count; ++i) {
    const Vec3 cell(i % side, (i / side) % side, i / (side * side));
    const Vec3 centre = all_reach ? cell : Vec3(cell + random.vector(0.5));
    const Mat4 rest = make_affine(random.rotation(std::numbers::pi), centre);
    const Mat4 pose =
        make_affine(random.rotation(1.5) * random.stretch(0.8, 1.25) * linear_part(rest), centre + random.vector(0.5));
    const ProbeParameters p = parametrise(rest, pose);
    scene.frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
    scene.frame.weight_probes.push_back({centre, radius, 1.0});
  }
  const double lo = all_reach ? 0.0 : radius;
  const double hi = all_reach ? 1.0 : (side - 1) - radius;
  scene.rest.resize(3 * points);
  for (double& v : scene.rest) v = random.uniform(lo, hi);
  return scene;
}

void time_many_probes(benchmark::State& state, BlendMode mode, int probe_count, detail::ProbeSearch search,
                      std::size_t points) {
  const ManyProbeScene scene = make_many_probe_scene(mode, probe_count, points);
  std::vector<double> out(3 * points);
  const PointBuffers buffers{scene.rest, out, {}, {}, {}};
  for (auto _ : state) {
    detail::deform_points(scene.frame, buffers, search);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(points));
  // How many probes reach a point (the scene's promise), and how many the grid lists.
  const ProbeGrid grid(scene.frame.weight_probes, 1.0);
  double reach = 0.0, listed = 0.0;
  const std::size_t sample = std::min<std::size_t>(points, 2000);
  for (std::size_t i = 0; i < sample; ++i) {
    const Vec3 x(scene.rest[3 * i], scene.rest[3 * i + 1], scene.rest[3 * i + 2]);
    const auto candidates = grid.candidates(x);
    listed += static_cast<double>(candidates.size());
    for (const std::uint32_t k : candidates) {
      const WeightProbe& p = scene.frame.weight_probes[k];
      reach += (x - p.centre).norm() < p.radius ? 1.0 : 0.0;
    }
  }
  state.counters["in_reach"] = reach / static_cast<double>(sample);
  state.counters["listed"] = listed / static_cast<double>(sample);
}

// `cell_per_reach`: the CPU backends' (kCellPerReach) or the shader's
// (shader_cell_per_reach); `listed`: candidates a point, over the scene's points.
void time_grid_build(benchmark::State& state, int probe_count, double cell_per_reach) {
  const ManyProbeScene scene = make_many_probe_scene(BlendMode::Lie, probe_count, 2000);
  for (auto _ : state) {
    const ProbeGrid grid(scene.frame.weight_probes, 1.0, cell_per_reach);
    benchmark::DoNotOptimize(grid.indices().data());
  }
  const ProbeGrid grid(scene.frame.weight_probes, 1.0, cell_per_reach);
  double listed = 0.0;
  for (std::size_t i = 0; 3 * i < scene.rest.size(); ++i) {
    const Vec3 x(scene.rest[3 * i], scene.rest[3 * i + 1], scene.rest[3 * i + 2]);
    listed += static_cast<double>(grid.candidates(x).size());
  }
  state.counters["cells"] = static_cast<double>(grid.cell_start().size() - 1);
  state.counters["entries"] = static_cast<double>(grid.indices().size());
  state.counters["longest"] = static_cast<double>(grid.max_cell_probes());
  state.counters["listed"] = listed / static_cast<double>(scene.rest.size() / 3);
}

// many_probes/<mode>/<brute|grid>/probes:<M>: deform_points with the cutoff falloff, points
// per wall-clock second; <mode> lie (its own kernel), linear and quat (the generic path, a
// cheap and a costlier blend); brute force visits every probe at every point, the grid only the
// listed ones. Brute force at 10,000 probes runs on a tenth of the points (a second a pass).
// .../points:1000000: the 8-probe and 10,000-probe rows again on 1M points.
// many_probes/grid_build/probes:<M>: one ProbeGrid, as deform_points builds per call;
// .../grid_build/shader/probes:<M>: the Vulkan backend's, of finer cells.
void register_many_probes() {
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear, BlendMode::Quat}) {
    for (const int m : {8, 1'000, 10'000, 100'000}) {
      for (const auto search : {detail::ProbeSearch::BruteForce, detail::ProbeSearch::Grid}) {
        const bool brute = search == detail::ProbeSearch::BruteForce;
        if (brute && m > 10'000) continue;
        const std::size_t points = brute && m >= 10'000 ? kManyProbePoints / 10 : kManyProbePoints;
        const std::string name =
            "many_probes/" + std::string(blend_mode_name(mode)) + (brute ? "/brute" : "/grid") + probes_suffix(m);
        benchmark::RegisterBenchmark(name.c_str(), time_many_probes, mode, m, search, points)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
    }
  }
  // The headline comparison again on 1M points: denser points make a block's points closer
  // together, so a block sees fewer probes beyond the ones in reach.
  for (const BlendMode mode : {BlendMode::Lie, BlendMode::Linear}) {
    for (const auto& [m, search] :
         {std::pair{8, detail::ProbeSearch::BruteForce}, std::pair{10'000, detail::ProbeSearch::Grid}}) {
      const std::string name = "many_probes/" + std::string(blend_mode_name(mode)) + (m == 8 ? "/brute" : "/grid") +
                               probes_suffix(m) + "/points:1000000";
      benchmark::RegisterBenchmark(name.c_str(), time_many_probes, mode, m, search, std::size_t{1'000'000})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  for (const int m : {1'000, 10'000, 100'000}) {
    benchmark::RegisterBenchmark(("many_probes/grid_build" + probes_suffix(m)).c_str(), time_grid_build, m,
                                 kCellPerReach)
        ->Unit(benchmark::kMicrosecond);
    const double shader_cell = shader_cell_per_reach(static_cast<std::size_t>(m));
    benchmark::RegisterBenchmark(("many_probes/grid_build/shader" + probes_suffix(m)).c_str(), time_grid_build, m,
                                 shader_cell)
        ->Unit(benchmark::kMicrosecond);
  }
}

// ---- The closed forms on one double and on one block of Lanes (math/lanes.hpp).

using detail::kLanes;
using detail::Lanes;

// Lane k of block b is input (b kLanes + k) mod kInputs.
template <class Get>
std::vector<Lanes> lanes_of(std::size_t blocks, Get get) {
  std::vector<Lanes> result(blocks);
  for (std::size_t b = 0; b < blocks; ++b) {
    for (std::size_t k = 0; k < kLanes; ++k) {
      detail::lane(result[b], k) = get((b * kLanes + k) % kInputs);
    }
  }
  return result;
}

// The inputs of the closed forms as numbers of type T: ω's three components, Y's six
// entries, c and t. For Lanes, kInputs / kLanes blocks.
template <class T>
struct ClosedFormInputs {
  std::vector<std::array<T, 3>> omegas, centres, displacements;
  std::vector<Sym3Of<T>> log_stretches;
};

template <class T>
ClosedFormInputs<T> closed_form_inputs() {
  const MathInputs& in = inputs();
  const std::size_t count = std::is_same_v<T, double> ? kInputs : kInputs / kLanes;
  const auto number = [count](auto get) {
    if constexpr (std::is_same_v<T, double>) {
      std::vector<double> v;
      for (std::size_t i = 0; i < count; ++i) v.push_back(get(i));
      return v;
    } else {
      return lanes_of(count, get);
    }
  };
  const auto vec3 = [&](const std::vector<Vec3>& values) {
    std::array<std::vector<T>, 3> parts;
    for (int c = 0; c < 3; ++c) {
      parts[c] = number([&values, c](std::size_t i) { return values[i][c]; });
    }
    std::vector<std::array<T, 3>> result;
    for (std::size_t i = 0; i < count; ++i) result.push_back({parts[0][i], parts[1][i], parts[2][i]});
    return result;
  };
  std::vector<Vec3> centres, displacements;
  for (const ProbeParameters& p : in.parameters) {
    centres.push_back(p.centre);
    displacements.push_back(p.displacement);
  }
  ClosedFormInputs<T> result;
  result.omegas = vec3(in.omegas);
  result.centres = vec3(centres);
  result.displacements = vec3(displacements);
  const auto entry = [&in](int r, int c) {
    return [&in, r, c](std::size_t i) { return in.parameters[i].log_stretch(r, c); };
  };
  const std::vector<T> xx = number(entry(0, 0)), yy = number(entry(1, 1)), zz = number(entry(2, 2)),
                       xy = number(entry(0, 1)), xz = number(entry(0, 2)), yz = number(entry(1, 2));
  for (std::size_t i = 0; i < count; ++i) {
    result.log_stretches.push_back({xx[i], yy[i], zz[i], xy[i], xz[i], yz[i]});
  }
  return result;
}

template <class T>
void time_closed_form(benchmark::State& state, int kernel) {
  const ClosedFormInputs<T> in = closed_form_inputs<T>();
  const std::size_t count = in.omegas.size();
  std::size_t i = 0;
  for (auto _ : state) {
    switch (kernel) {
      case 0: {
        auto r = detail::exp_so3_closed_form(in.omegas[i][0], in.omegas[i][1], in.omegas[i][2]);
        benchmark::DoNotOptimize(r);
        break;
      }
      case 1: {
        auto l = detail::eigenvalues_sym3(in.log_stretches[i]);
        benchmark::DoNotOptimize(l);
        break;
      }
      case 2: {
        auto s = detail::exp_sym3(in.log_stretches[i]);
        benchmark::DoNotOptimize(s);
        break;
      }
      default: {
        auto map = detail::compose_lie(in.omegas[i], in.log_stretches[i], in.centres[i], in.displacements[i]);
        benchmark::DoNotOptimize(map);
        break;
      }
    }
    if (++i == count) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(detail::lane_count<T>));
}

void register_closed_forms() {
  const std::array<std::string, 4> kernels = {"exp_so3_closed_form", "eigenvalues_sym3", "exp_sym3", "compose_lie"};
  for (int k = 0; k < 4; ++k) {
    const std::string name = "lanes/" + kernels[static_cast<std::size_t>(k)];
    benchmark::RegisterBenchmark((name + "/double").c_str(), time_closed_form<double>, k);
    benchmark::RegisterBenchmark((name + "/Lanes").c_str(), time_closed_form<Lanes>, k);
  }
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  // The default minimum time first, so that the caller's flags (parsed in order) override it.
  std::string default_min_time = probedeform::kDefaultMinTime;
  std::vector<char*> args(argv, argv + argc);
  args.insert(args.begin() + 1, default_min_time.data());
  int count = static_cast<int>(args.size());
  args.push_back(nullptr);
  return probedeform::bench::run_google_benchmarks(count, args.data(), [] {
    probedeform::register_math_functions();
    probedeform::register_closed_forms();
    probedeform::register_probe_counts();
    probedeform::register_many_probes();
  });
}
