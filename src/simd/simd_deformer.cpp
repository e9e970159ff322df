#include "simd/simd_deformer.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "deform/float_origin.hpp"
#include "deform/grid_order.hpp"
#include "deform/grid_staging.hpp"
#include "math/sym3_closed_form.hpp"
#include "simd/simd_kernel.hpp"
#include "util/flush_denormals.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform::simd {

namespace {

using detail::KernelFrame;
using detail::KernelRamp;
using detail::ProbeRecord;

// Points per TBB task: small enough to balance two to a few dozen cores, large enough that
// a task's scratch costs nothing next to its blends. A multiple of the kernel's block. With
// the grid, a chunk is 4096 consecutive points of grid order, a compact region (a few
// cells). No result depends on it: each point's local origin is the rig's, or its cell's.
constexpr std::size_t kChunkPoints = 4096;
static_assert(kChunkPoints % detail::kBlock == 0);

// The kernel leaves alone exactly the points that point_isolation.hpp's float_special names.
static_assert(kFloatCoordinateLimit == static_cast<double>(std::uint64_t{1} << detail::kFloatLimitExponent));

// A task's census, added to the call's once at its end.
class CallCensus {
 public:
  void add(const detail::KernelCensus& task) {
    special_.fetch_add(task.special, std::memory_order_relaxed);
    non_finite_.fetch_add(task.non_finite, std::memory_order_relaxed);
  }
  FloatCensus total() const { return {special_.load(), non_finite_.load()}; }

 private:
  std::atomic<std::size_t> special_{0}, non_finite_{0};
};

// The local origin of the points of a grid cell (cell_of's index): its centre, so that they
// and the cell's candidates lie within a cell and a reach of it; outside the grid, `outside`.
std::array<double, 3> cell_origin(const ProbeGrid& grid, std::int64_t cell, const Vec3& outside) {
  if (cell < 0) return {outside.x(), outside.y(), outside.z()};
  const auto index = static_cast<std::uint64_t>(cell);
  const std::array<std::uint32_t, 3>& dims = grid.dims();
  const std::array<std::uint64_t, 3> k = {index % dims[0], index / dims[0] % dims[1], index / dims[0] / dims[1]};
  std::array<double, 3> origin{};
  for (int a = 0; a < 3; ++a) origin[a] = grid.origin()(a) + (static_cast<double>(k[a]) + 0.5) * grid.cell_size();
  return origin;
}

// Off x86-64 (no PROBEDEFORM_SIMD_X86, src/CMakeLists.txt) the baseline kernel is the only
// one built, and __builtin_cpu_supports knows none of the x86 features.
bool cpu_has(Isa isa) {
#if defined(PROBEDEFORM_SIMD_X86)
  __builtin_cpu_init();
  switch (isa) {
    case Isa::Baseline:
      return true;
    case Isa::Avx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::Avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }
  return false;
#else
  return isa == Isa::Baseline;
#endif
}

detail::KernelTable kernel_of([[maybe_unused]] Isa isa) {
#if defined(PROBEDEFORM_SIMD_X86)
  switch (isa) {
    case Isa::Avx512:
      return detail::avx512::kernel_table();
    case Isa::Avx2:
      return detail::avx2::kernel_table();
    case Isa::Baseline:
      break;
  }
#endif
  return detail::baseline::kernel_table();
}

// The rig's weight settings as the kernel reads them; owns the curves' floats.
struct KernelSettings {
  explicit KernelSettings(const DeformFrame& frame) {
    const WeightConfig& config = frame.weights;
    const std::array<const WeightSettings*, 3> ramps = {&config.rotation, &config.stretch, &config.translation};
    kernel.probes = frame.probes.size();
    kernel.components_equal = config.components_equal();
    kernel.envelope = static_cast<float>(config.envelope);
    kernel.signed_weights = std::any_of(frame.weight_probes.begin(), frame.weight_probes.end(),
                                        [](const WeightProbe& w) { return !(w.strength >= 0.0); });
    for (std::size_t r = 0; r < 3; ++r) {
      const WeightSettings& s = *ramps[r];
      KernelRamp& k = kernel.ramps[r];
      assert(s.falloff != Falloff::Harmonic);
      k.falloff = s.falloff == Falloff::Inverse  ? detail::kInverse
                  : s.falloff == Falloff::Cutoff ? detail::kCutoff
                                                 : detail::kCurve;
      switch (s.normalisation) {
        case Normalisation::Linear:
          k.normalisation = detail::kLinear;
          break;
        case Normalisation::Cap:
          k.normalisation = detail::kCap;
          break;
        case Normalisation::None:
          k.normalisation = detail::kNone;
          break;
        case Normalisation::Softmax:
          k.normalisation = detail::kSoftmax;
          break;
      }
      k.power = static_cast<float>(s.power);
      k.square = s.power == 2.0;
      for (const auto& [u, f] : s.curve) {
        curve_u[r].push_back(static_cast<float>(u));
        curve_f[r].push_back(static_cast<float>(f));
      }
      k.curve_u = curve_u[r].data();
      k.curve_f = curve_f[r].data();
      k.curve_count = s.curve.size();
    }
  }
  KernelSettings(const KernelSettings&) = delete;
  KernelSettings& operator=(const KernelSettings&) = delete;

  KernelFrame kernel;
  std::array<std::vector<float>, 3> curve_u, curve_f;
};

// The probes' records relative to `origin`: differences in double, then rounded.
void prepare_records(const DeformFrame& frame, const double* origin, std::vector<ProbeRecord>& records) {
  records.resize(frame.probes.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const WeightProbe& w = frame.weight_probes[i];
    const ProbeParameters& p = frame.probes[i].parameters;
    ProbeRecord& r = records[i];
    for (int k = 0; k < 3; ++k) {
      r.centre[k] = static_cast<float>(w.centre(k) - origin[k]);
      r.omega[k] = static_cast<float>(p.omega(k));
      r.displacement[k] = static_cast<float>(p.displacement(k));
      r.blend_centre[k] = static_cast<float>(p.centre(k) - origin[k]);
    }
    r.reach2 = std::numeric_limits<float>::infinity();  // brute force: no filter
    r.radius = static_cast<float>(w.radius);
    r.strength = static_cast<float>(w.strength);
    r.strength_radius = static_cast<float>(w.strength * w.radius);
    const double on_centre = kOnCentreDistance * kOnCentreDistance * w.radius * w.radius;
    r.on_centre = std::max(static_cast<float>(on_centre), std::numeric_limits<float>::min());
    const Sym3 y = to_sym3(p.log_stretch);
    const std::array<double, 6> y6 = {y.xx, y.yy, y.zz, y.xy, y.xz, y.yz};
    for (int k = 0; k < 6; ++k) r.log_stretch[k] = static_cast<float>(y6[k]);
  }
}

// PointBuffers' J and R_J outputs as the kernel writes them: both or neither; where a call
// asks for one only, the other goes to `spare`.
struct MapOutputs {
  MapOutputs(const PointBuffers& points, std::size_t n) {
    if (points.linear_maps.empty() && points.rotations.empty()) return;
    if (points.linear_maps.empty() || points.rotations.empty()) spare.resize(9 * n);
    linear = points.linear_maps.empty() ? spare.data() : points.linear_maps.data();
    rotations = points.rotations.empty() ? spare.data() : points.rotations.data();
  }
  bool wanted() const { return linear != nullptr; }

  std::vector<double> spare;
  double* linear = nullptr;
  double* rotations = nullptr;
};

// Point i's J and R_J (9 doubles each at 9 i) rounded into PointBuffers::float_maps (n points).
void round_into_columns(std::span<const double> linear, std::span<const double> rotations, std::size_t i,
                        std::span<float> columns, std::size_t n) {
  for (std::size_t k = 0; k < 9; ++k) {
    columns[k * n + i] = static_cast<float>(linear[9 * i + k]);
    columns[(9 + k) * n + i] = static_cast<float>(rotations[9 * i + k]);
  }
}

// `points` with double maps in place of its float columns: those the caller gave, else
// `linear` and `rotations` (resized here to 9N each).
PointBuffers with_double_maps(const PointBuffers& points, std::vector<double>& linear, std::vector<double>& rotations) {
  const std::size_t n = points.rest.size() / 3;
  PointBuffers doubles = points;
  doubles.float_maps = {};
  if (points.linear_maps.empty()) {
    linear.resize(9 * n);
    doubles.linear_maps = linear;
  }
  if (points.rotations.empty()) {
    rotations.resize(9 * n);
    doubles.rotations = rotations;
  }
  return doubles;
}

// `call` with PointBuffers' float columns asked for as double maps, then rounded into the
// columns: where the kernel does not write them itself (another mode's reference, the grid
// path).
template <class Call>
IsolatedPoints through_double_maps(const PointBuffers& points, const Call& call) {
  if (points.float_maps.empty()) return call(points);
  const std::size_t n = points.rest.size() / 3;
  std::vector<double> linear, rotations;
  const PointBuffers doubles = with_double_maps(points, linear, rotations);
  const IsolatedPoints isolated = call(doubles);
  for (std::size_t i = 0; i < n; ++i)
    round_into_columns(doubles.linear_maps, doubles.rotations, i, points.float_maps, n);
  return isolated;
}

std::size_t scratch_floats(std::size_t probes, bool reach_filter = false) {
  static_assert(sizeof(std::uint32_t) == sizeof(float));  // the reach filter's kept indices
  return 3 * probes * detail::kBlock + detail::kBlock + (reach_filter ? probes : 0);
}

// --- the probe grid (weights/probe_grid.hpp) ---------------------------------------------
//
// Where every ramp's reach is bounded (cutoff, curve; not softmax) and there are at least
// kGridMinProbes probes: one grid per call, the points visited in grid order (by cell, then
// by octant inside the cell), blocks of up to kBlock consecutive points of that order, and
// per block the kernel runs over its candidates only.
//  - Deforming: a block never spans cells (it ends where its cell does), and its candidates
//    are its cell's list, gathered once per run of blocks in that cell. Blocks that spanned
//    cells took the union of their lists less the probes missing their box: at 10,000
//    probes, bench --backend simd --weights cutoff, 2 threads, cutting them is 1.5x faster
//    at 100k points (0.0091-0.0102 -> 0.0060-0.0068 s), 1.1-1.2x at 1M (0.029-0.035 ->
//    0.026-0.029 s), though the cut blocks leave lanes idle.
//  - Velocity, where the two frames' grids are the same (the spheres did not move): the
//    same, with each frame's list of the cell (bench_simd_deform reach/velocity/probes:10000/
//    spheres_still, one thread: 132-137 -> 73-79 ms). Where they moved, the second frame's
//    cells are not sorted, so a block takes, for each frame, the union of its points' cells'
//    lists less the probes whose grown reach misses the block's bounding box.
// The records are gathered into a per-task array; the kernel then drops the probes out of
// reach of each vector of lanes (KernelFrame::reach_filter). Whether a grid applies, the
// order and the prefetch are deform/grid_order.hpp's, as on the CPU path. The points'
// arrays are staged in the order's partition (deform/grid_staging.hpp) around the visit:
// bench_simd_deform reach/simd/.../probes:10000/grid/points:10000000, one thread, the order
// kept, 930 -> 314-334 ms; at 1M points, where the arrays nearly fit the cache, 39.5 ->
// 38.0 ms.

// Below this many probes brute force (the kernel over every probe) is used. Measured
// (bench/simd_deform reach/probes:{32,64,96,128}: jittered lattices, ~7 probes in reach,
// cutoff, 1M points, avx512, one thread, CPU time, best of 5, three runs), in ms a call:
// brute 21.5-25.3, 35.0-37.9, 47.5-62.4, 60.9-64.3; grid 36.4-37.8, 40.8-42.2, 41.1-53.0,
// 41.3-46.0. Hence 80 (the CPU path's is 32). It was 48 until brute force's lanes out of
// reach stopped taking an underflowing multiply (simd_kernel.inc), which sped it up more.
constexpr std::size_t kGridMinProbes = 80;

// A probe is dropped from a block only when its float weight is exactly 0 at every point of
// it: its reach factor · r grown by kReachSlack relatively and by kFloatSlack times the size
// of the float coordinates (relative to the chunk's origin) that the kernel's distance
// rounds, far above float's few ulps. So a block's sums are over the same nonzero terms, in
// the same (ascending) order, as the brute force's over every probe.
constexpr double kReachSlack = 1e-5;
constexpr double kFloatSlack = 1e-6;

// One frame's grid, and what a block gathers from: the records' origin-free parts and the
// two centres in double (made relative to each chunk's origin when gathered).
struct GridProbes {
  GridProbes(const DeformFrame& frame, double factor, KeptProbeGrid& kept)
      : grid_(kept.grid(frame.weight_probes, factor)) {
    const double zero[3] = {0.0, 0.0, 0.0};
    prepare_records(frame, zero, base);
    for (std::size_t i = 0; i < base.size(); ++i) {
      const double reach = (1.0 + kReachSlack) * factor * frame.weight_probes[i].radius;
      base[i].reach2 = static_cast<float>(reach * reach);
    }
    centres.resize(frame.probes.size());
    for (std::size_t i = 0; i < centres.size(); ++i) {
      const Vec3& c = frame.weight_probes[i].centre;
      const Vec3& b = frame.probes[i].parameters.centre;
      const double reach = (1.0 + kReachSlack) * factor * frame.weight_probes[i].radius;
      centres[i] = {c.x(), c.y(), c.z(), reach, b.x(), b.y(), b.z(), 0.0};
      largest_reach = std::max(largest_reach, reach);
    }
  }

  const ProbeGrid& grid() const { return *grid_; }
  // Whether the two frames' grids are the same: one object (KeptProbeGrid keeps it while
  // the spheres stay), or equal cells and lists.
  bool same_grid(const GridProbes& other) const { return grid_ == other.grid_ || grid() == other.grid(); }

  std::vector<ProbeRecord> base;
  // Per probe: the weight centre, its grown reach (1 + kReachSlack) · factor · r, the blend
  // centre, padding (one cache line per two probes).
  std::vector<std::array<double, 8>> centres;
  double largest_reach = 0.0;

 private:
  std::shared_ptr<const ProbeGrid> grid_;
};

std::optional<GridProbes> make_grid(const DeformFrame& frame, std::size_t points,
                                    probedeform::detail::ProbeSearch search, KeptProbeGrid& kept) {
  const std::optional<double> factor = grid_reach_factor(frame, search, points, kGridMinProbes);
  if (!factor) return {};
  return std::optional<GridProbes>(std::in_place, frame, *factor, kept);
}

// A task's gather of one block's candidates, for one frame.
struct BlockProbes {
 public:
  std::vector<std::uint32_t> merged, buffer, kept;
  std::vector<ProbeRecord> records;
  KernelFrame frame;

  // The block's candidates among `cells` whose grown reach meets the box lo .. hi (double),
  // as records relative to `origin`; frame.probes says how many.
  void gather(const GridProbes& probes, const KernelFrame& settings, std::span<const std::int64_t> cells,
              const double* lo, const double* hi, const double* origin) {
    const std::span<const std::uint32_t> candidates = probes.grid().union_of_cells(cells, merged, buffer);
    if (kept.size() < candidates.size()) {
      kept.resize(candidates.size());
      records.resize(candidates.size());
    }
    // The float coordinates the kernel rounds: the block's, relative to the origin, and a
    // kept probe's centre, within its reach of the box.
    double extent = 0.0;
    for (int k = 0; k < 3; ++k) extent = std::max({extent, std::abs(lo[k] - origin[k]), std::abs(hi[k] - origin[k])});
    const double pad = kFloatSlack * (2.0 * extent + probes.largest_reach);
    std::size_t n = 0;
    for (const std::uint32_t i : candidates) {  // branch-free: which probes meet is a coin toss
      const std::array<double, 8>& c = probes.centres[i];
      const double dx = std::max(std::max(lo[0] - c[0], c[0] - hi[0]), 0.0);
      const double dy = std::max(std::max(lo[1] - c[1], c[1] - hi[1]), 0.0);
      const double dz = std::max(std::max(lo[2] - c[2], c[2] - hi[2]), 0.0);
      const double reach = c[3] + pad;
      kept[n] = i;
      n += dx * dx + dy * dy + dz * dz < reach * reach ? 1 : 0;
    }
    for (std::size_t j = 0; j < n; ++j) record(probes, kept[j], origin, records[j]);
    frame = settings;
    frame.probes = n;
    frame.reach_filter = true;
    cached_cell = kNoCell;
  }

  // A block inside one cell: that cell's whole list, unfiltered, gathered once for the run
  // of blocks in it (about 14 blocks a cell at 1M points and 8 probes in reach): the extra
  // probes (about twice the filtered count) cost the kernel less than a filter per block
  // would.
  void gather_cell(const GridProbes& probes, const KernelFrame& settings, std::int64_t cell, const double* origin) {
    if (cell == cached_cell) return;
    const std::span<const std::uint32_t> list =
        cell < 0 ? std::span<const std::uint32_t>() : probes.grid().cell_probes(static_cast<std::size_t>(cell));
    if (records.size() < list.size()) records.resize(list.size());
    for (std::size_t j = 0; j < list.size(); ++j) record(probes, list[j], origin, records[j]);
    frame = settings;
    frame.probes = list.size();
    frame.reach_filter = true;
    cached_cell = cell;
  }

 private:
  static constexpr std::int64_t kNoCell = -2;
  std::int64_t cached_cell = kNoCell;  // the cell whose list `records` holds, if any

  static void record(const GridProbes& probes, std::uint32_t i, const double* origin, ProbeRecord& r) {
    const std::array<double, 8>& c = probes.centres[i];
    r = probes.base[i];
    for (int k = 0; k < 3; ++k) {
      r.centre[k] = static_cast<float>(c[k] - origin[k]);
      r.blend_centre[k] = static_cast<float>(c[4 + k] - origin[k]);
    }
  }
};

// How many points the block at position `first` of grid order takes: up to kBlock before
// `end`, cut where the cell of `first` ends (`cell` is in runs of one cell, -1 last).
std::size_t block_in_cell(std::span<const std::int64_t> cell, std::size_t first, std::size_t end) {
  const auto block = cell.subspan(first, std::min(detail::kBlock, end - first));
  const std::int64_t own = block.front();
  if (block.back() == own) return block.size();
  return static_cast<std::size_t>(std::find_if(block.begin(), block.end(), [own](std::int64_t c) { return c != own; }) -
                                  block.begin());
}

// The box of points `indices` (count of them) but those the kernel leaves alone (a NaN
// would empty it, 1e300 fill it); empty (lo > hi) where there are only such points.
void bounding_box(const double* rest, const std::uint32_t* indices, std::size_t count, double* lo, double* hi) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -std::numeric_limits<double>::infinity();
  }
  for (std::size_t l = 0; l < count; ++l) {
    const double* x = rest + 3 * static_cast<std::size_t>(indices[l]);
    if (float_special(x, nullptr)) continue;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], x[k]);
      hi[k] = std::max(hi[k], x[k]);
    }
  }
}

Isa environment_isa(Isa best) {
  const char* asked = std::getenv("PROBEDEFORM_SIMD");
  if (asked == nullptr) return best;
  for (Isa isa : {Isa::Baseline, Isa::Avx2, Isa::Avx512}) {
    if (isa_name(isa) == asked && static_cast<int>(isa) <= static_cast<int>(best)) return isa;
  }
  return best;
}

}  // namespace

std::string_view isa_name(Isa isa) {
  switch (isa) {
    case Isa::Baseline:
      return "baseline";
    case Isa::Avx2:
      return "avx2";
    case Isa::Avx512:
      return "avx512";
  }
  return "baseline";
}

bool isa_supported(Isa isa) {
  static const std::array<bool, 3> supported = {cpu_has(Isa::Baseline), cpu_has(Isa::Avx2), cpu_has(Isa::Avx512)};
  return supported[static_cast<std::size_t>(isa)];
}

Isa best_isa() {
  static const Isa best = [] {
    Isa found = Isa::Baseline;
    for (Isa isa : {Isa::Avx2, Isa::Avx512}) {
      if (isa_supported(isa)) found = isa;
    }
    return environment_isa(found);
  }();
  return best;
}

SimdDeformer::SimdDeformer() : isa_(best_isa()) {}

SimdDeformer::SimdDeformer(Isa isa) : isa_(isa) { assert(isa_supported(isa)); }

SimdDeformer::SimdDeformer(Isa isa, probedeform::detail::ProbeSearch search) : isa_(isa), search_(search) {
  assert(isa_supported(isa));
}

std::string SimdDeformer::description() const {
  return "simd (" + std::string(isa_name(isa_)) + ", " + std::to_string(tbb::this_task_arena::max_concurrency()) +
         " threads)";
}

bool SimdDeformer::blends(BlendMode mode) { return mode == BlendMode::Lie; }

IsolatedPoints SimdDeformer::deform_points(const DeformFrame& frame, const PointBuffers& points) const {
  if (!blends(frame.blend)) {
    return through_double_maps(points, [&](const PointBuffers& with) { return deform_isolated(frame, with); });
  }
  const std::size_t n = points.rest.size() / 3;
  assert(points.deformed.size() == 3 * n);
  assert(points.float_maps.empty() || points.float_maps.size() == 18 * n);
  assert(points.mask.empty() || points.mask.size() == n);
  if (n == 0) return {};
  const KernelSettings settings(frame);
  const Vec3 rig_origin = float_origin(frame);
  const MapOutputs maps(points, n);
  CallCensus census;
  if (const std::optional<GridProbes> grid = make_grid(frame, n, search_, kept_grid_)) {
    if (!points.float_maps.empty()) {
      return through_double_maps(points, [&](const PointBuffers& with) { return deform_points(frame, with); });
    }
    GridBuffers buffers = grid_buffers_.take();
    const PointGridOrder& order = buffers.order;
    // Staged (grid_staging.hpp), each in the partition's layout: the positions (deformed in
    // place; during the key pass where the order stands), the vectors and the normals
    // (changed in place), the mask.
    std::vector<std::span<double>> in_place = points.vectors;
    in_place.insert(in_place.end(), points.normals.begin(), points.normals.end());
    std::vector<HugePageVector<double>>& staged = buffers.staged;
    staged.resize(std::max(staged.size(), 4 + in_place.size()));
    staged[0].resize(points.rest.size());
    point_grid_order(grid->grid(), points.rest, true, buffers.order, staged[0]);
    double* positions = staged[0].data();
    std::vector<double*> staged_in_place;
    for (std::size_t a = 0; a < in_place.size(); ++a) {
      staged_in_place.push_back(stage_points(order, in_place[a], 3, staged[1 + a]).data());
    }
    const double* mask =
        points.mask.empty() ? nullptr : stage_points(order, points.mask, 1, staged[1 + in_place.size()]).data();
    // J and R_J, written at the points' staged positions (after the mask's array).
    HugePageVector<double>& staged_linear = staged[2 + in_place.size()];
    HugePageVector<double>& staged_rotations = staged[3 + in_place.size()];
    if (maps.wanted()) {
      staged_linear.resize(9 * n);
      staged_rotations.resize(9 * n);
    }
    const detail::KernelPoints staged_points{positions,
                                             positions,
                                             mask,
                                             staged_in_place.data(),
                                             points.vectors.size(),
                                             staged_in_place.data() + points.vectors.size(),
                                             points.normals.size(),
                                             maps.wanted() ? staged_linear.data() : nullptr,
                                             maps.wanted() ? staged_rotations.data() : nullptr};
    const detail::DeformBlock deform = kernel_of(isa_).deform_block;
    std::vector<const double*> prefetched = {positions};
    prefetched.insert(prefetched.end(), staged_in_place.begin(), staged_in_place.end());
    const PointPrefetch prefetch(order.partition_position, std::move(prefetched), mask);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kChunkPoints),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        const FlushDenormals flush;  // each task, on whichever thread runs it
                        const std::uint32_t* indices = order.partition_position.data();
                        BlockProbes block;
                        std::vector<float> scratch;
                        detail::KernelCensus task;
                        for (std::size_t first = range.begin(), count = 0; first < range.end(); first += count) {
                          count = block_in_cell(order.cell, first, range.end());
                          prefetch.ahead(first, count, range.end());
                          const std::int64_t cell = order.cell[first];
                          const std::array<double, 3> origin = cell_origin(grid->grid(), cell, rig_origin);
                          block.gather_cell(*grid, settings.kernel, cell, origin.data());
                          if (scratch.size() < scratch_floats(block.frame.probes, true))
                            scratch.resize(scratch_floats(block.frame.probes, true));
                          deform(block.frame, block.records.data(), staged_points, indices + first, count,
                                 origin.data(), scratch.data(), task);
                        }
                        census.add(task);
                      });
    unstage_points(order, staged[0], 3, points.deformed);
    for (std::size_t a = 0; a < in_place.size(); ++a) unstage_points(order, staged[1 + a], 3, in_place[a]);
    if (maps.wanted()) {
      unstage_points(order, staged_linear, 9, std::span(maps.linear, 9 * n));
      unstage_points(order, staged_rotations, 9, std::span(maps.rotations, 9 * n));
    }
    grid_buffers_.give_back(std::move(buffers));
    return finish_float_deform(frame, points, census.total());
  }
  std::vector<double*> vectors, normals;
  for (const auto& v : points.vectors) vectors.push_back(v.data());
  for (const auto& v : points.normals) normals.push_back(v.data());
  const detail::KernelPoints kernel_points{points.rest.data(),
                                           points.deformed.data(),
                                           points.mask.empty() ? nullptr : points.mask.data(),
                                           vectors.data(),
                                           vectors.size(),
                                           normals.data(),
                                           normals.size(),
                                           maps.linear,
                                           maps.rotations,
                                           points.float_maps.empty() ? nullptr : points.float_maps.data(),
                                           n};
  const detail::DeformRange deform = kernel_of(isa_).deform;
  const double origin[3] = {rig_origin.x(), rig_origin.y(), rig_origin.z()};
  std::vector<ProbeRecord> records;
  prepare_records(frame, origin, records);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kChunkPoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      const FlushDenormals flush;  // each task, on whichever thread runs it
                      std::vector<float> scratch(scratch_floats(frame.probes.size()));
                      detail::KernelCensus task;
                      deform(settings.kernel, records.data(), kernel_points, range.begin(), range.end(), origin,
                             scratch.data(), task);
                      census.add(task);
                    });
  const FloatCensus total = census.total();
  if (points.float_maps.empty() || total.special == 0) return finish_float_deform(frame, points, total);
  // The far points' maps come from the reference, in double: rounded into the columns (the
  // kernel gave the others', and the identity to the points left unchanged).
  std::vector<double> linear, rotations;
  const PointBuffers doubles = with_double_maps(points, linear, rotations);
  const IsolatedPoints isolated = finish_float_deform(frame, doubles, total);
  for (std::size_t i = 0; i < n; ++i) {
    if (point_kind(points.rest, points.mask, i) == PointKind::Far)
      round_into_columns(doubles.linear_maps, doubles.rotations, i, points.float_maps, n);
  }
  return isolated;
}

IsolatedPoints SimdDeformer::add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                                 std::span<const double> rest, std::span<const double> mask,
                                                 std::span<double> velocity) const {
  if (!blends(before.blend) || !blends(after.blend)) {
    return add_motion_velocity_isolated(before, after, fps, rest, mask, velocity);
  }
  const FloatCensus census = add_velocity_increments(before, after, fps, rest, mask, velocity);
  return finish_float_velocity(before, after, fps, rest, mask, velocity, census, [&](std::span<double> zeroed) {
    (void)add_velocity_increments(before, after, fps, rest, mask, zeroed);
  });
}

FloatCensus SimdDeformer::add_velocity_increments(const DeformFrame& before, const DeformFrame& after, double fps,
                                                  std::span<const double> rest, std::span<const double> mask,
                                                  std::span<double> velocity) const {
  const std::size_t n = rest.size() / 3;
  assert(velocity.size() == 3 * n);
  assert(mask.empty() || mask.size() == n);
  if (n == 0) return {};
  const KernelSettings settings_before(before), settings_after(after);
  const double* mask_data = mask.empty() ? nullptr : mask.data();
  const Vec3 rig_origin = float_origin(before, after);
  CallCensus census;
  std::optional<GridProbes> grid_before = make_grid(before, n, search_, kept_grid_),
                            grid_after = make_grid(after, n, search_, kept_grid_);
  if (grid_before && grid_after) {
    // Grid order by the first frame's grid; each frame's candidates from its own grid. A
    // block stays within one cell of the first frame's grid, whose centre is its origin.
    const bool same_grid = grid_before->same_grid(*grid_after);
    GridBuffers buffers = grid_buffers_.take();
    const PointGridOrder& order = buffers.order;
    // Staged (grid_staging.hpp): the positions (during the key pass where the order
    // stands), the velocities (added to in place), the mask.
    std::vector<HugePageVector<double>>& staged = buffers.staged;
    staged.resize(std::max<std::size_t>(staged.size(), 3));
    staged[0].resize(rest.size());
    point_grid_order(grid_before->grid(), rest, true, buffers.order, staged[0]);
    const double* positions = staged[0].data();
    double* velocities = stage_points(order, velocity, 3, staged[1]).data();
    const double* staged_mask = mask.empty() ? nullptr : stage_points(order, mask, 1, staged[2]).data();
    const detail::VelocityBlock kernel = kernel_of(isa_).velocity_block;
    const PointPrefetch prefetch(order.partition_position, {positions, velocities}, staged_mask);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, kChunkPoints), [&](const tbb::blocked_range<std::size_t>& range) {
          const FlushDenormals flush;  // each task, on whichever thread runs it
          const std::uint32_t* indices = order.partition_position.data();
          BlockProbes block_before, block_after;
          std::vector<float> scratch;
          std::array<std::int64_t, detail::kBlock> cells_after{};
          detail::KernelCensus task;
          for (std::size_t first = range.begin(), count = 0; first < range.end(); first += count) {
            count = block_in_cell(order.cell, first, range.end());
            prefetch.ahead(first, count, range.end());
            const std::int64_t cell = order.cell[first];
            const std::array<double, 3> origin = cell_origin(grid_before->grid(), cell, rig_origin);
            if (same_grid) {
              block_before.gather_cell(*grid_before, settings_before.kernel, cell, origin.data());
              block_after.gather_cell(*grid_after, settings_after.kernel, cell, origin.data());
            } else {
              double lo[3], hi[3];
              bounding_box(positions, indices + first, count, lo, hi);
              for (std::size_t l = 0; l < count; ++l) {
                const double* x = positions + 3 * static_cast<std::size_t>(indices[first + l]);
                cells_after[l] = grid_after->grid().cell_of(Vec3(x[0], x[1], x[2]));
              }
              std::sort(cells_after.begin(),
                        cells_after.begin() + static_cast<std::ptrdiff_t>(count));  // runs of one cell
              block_before.gather(*grid_before, settings_before.kernel, std::span(order.cell).subspan(first, count), lo,
                                  hi, origin.data());
              block_after.gather(*grid_after, settings_after.kernel, std::span(cells_after).first(count), lo, hi,
                                 origin.data());
            }
            const std::size_t probes = std::max(block_before.frame.probes, block_after.frame.probes);
            if (scratch.size() < scratch_floats(probes, true)) scratch.resize(scratch_floats(probes, true));
            kernel(block_before.frame, block_before.records.data(), block_after.frame, block_after.records.data(), fps,
                   positions, staged_mask, velocities, indices + first, count, origin.data(), scratch.data(), task);
          }
          census.add(task);
        });
    unstage_points(order, staged[1], 3, velocity);
    grid_buffers_.give_back(std::move(buffers));
    return census.total();
  }
  const detail::VelocityRange kernel = kernel_of(isa_).velocity;
  const double origin[3] = {rig_origin.x(), rig_origin.y(), rig_origin.z()};
  std::vector<ProbeRecord> records_before, records_after;
  prepare_records(before, origin, records_before);
  prepare_records(after, origin, records_after);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, kChunkPoints), [&](const tbb::blocked_range<std::size_t>& range) {
        const FlushDenormals flush;  // each task, on whichever thread runs it
        std::vector<float> scratch(scratch_floats(std::max(before.probes.size(), after.probes.size())));
        detail::KernelCensus task;
        kernel(settings_before.kernel, records_before.data(), settings_after.kernel, records_after.data(), fps,
               rest.data(), mask_data, velocity.data(), range.begin(), range.end(), origin, scratch.data(), task);
        census.add(task);
      });
  return census.total();
}

IsolatedPoints deform_points(const DeformFrame& frame, const PointBuffers& points) {
  return SimdDeformer().deform_points(frame, points);
}

IsolatedPoints add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                   std::span<const double> rest, std::span<const double> mask,
                                   std::span<double> velocity) {
  return SimdDeformer().add_motion_velocity(before, after, fps, rest, mask, velocity);
}

namespace detail {

std::span<const Isa> supported_isas() {
  static const std::vector<Isa> isas = [] {
    std::vector<Isa> found;
    for (Isa isa : {Isa::Baseline, Isa::Avx2, Isa::Avx512}) {
      if (isa_supported(isa)) found.push_back(isa);
    }
    return found;
  }();
  return isas;
}

}  // namespace detail

}  // namespace probedeform::simd
