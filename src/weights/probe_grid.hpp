#pragma once
// A uniform grid over the probes' spheres of reach (for rigs of many probes): in the `cutoff`
// and `curve` falloffs a probe's weight is exactly 0 beyond factor · r_i of its centre
// (math.md "Weights"), so a point needs only the probes whose sphere holds it, and the cost
// per point grows with the probes in reach instead of with all of them.
//
// Built once per frame on the CPU from the frame's WeightProbes (O(probes + entries));
// read by the CPU deformer through candidates(), and, flattened (origin, cell_size, dims,
// cell_start, indices), by the GPU shader. The lists are ascending, so a sum over a
// point's candidates adds the same nonzero terms in the same order as the sum over all
// probes: the brute-force result, to the last bit.
//
// Conservative: a cell lists every probe whose sphere, grown by a small pad (kGridPad in
// the .cpp: rounding of the cell computation, float32 on the GPU included), intersects the
// cell, so candidates(x) ⊇ {i : |x - c_i| < factor r_i}; it may list more, never fewer.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "math/types.hpp"
#include "weights/point_weights.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {

// How far, in units of its radius r_i, a probe of this ramp reaches: its final weight is
// exactly 0 at d >= factor · r_i. nullopt where the reach is unbounded: inverse falloff;
// softmax normalisation (exp(0) weighs every probe); a curve whose last f is not 0. For a
// curve: the u of the first point from which every later f is 0 (0 if that u is negative).
// Harmonic: nullopt.
std::optional<double> reach_factor(const WeightSettings& ramp);
// The largest of the three components' (one when components_equal()), or nullopt if any is
// unbounded.
std::optional<double> reach_factor(const WeightConfig& config);

// Cell size over the median reach radius. Smaller cells list fewer candidates per point but
// put each probe in more cells (about (2 r / cell + 1)³ boxes' worth): at 10,000 probes
// (bench_math's many_probes scene), 1.0 gives 39 candidates a point (8 in reach) and 207k
// entries, 1.5 gives 67 and 104k, 2.0 gives 105 and 74k, built in about 1.6, 1.3 and 0.8 ms
// (one core of a shared 2.1 GHz EPYC). The CPU deformers filter the candidates on whole
// blocks and barely feel the difference. The shader visits every candidate of every point:
// on lavapipe (bench_gpu_deform gpu/grid/, 10,648 probes) 1.0 gives 35 candidates and 1.45-
// 1.76M points/s (lie), 0.5 gives 18.5 and 2.15-2.44M. At 0.25 (and the cap at 64 cells a
// probe, which 0.5 needed no more than 16 of) a point has 13.1 candidates against 19.8 at
// 0.5, for 474k cells, 4.4M entries and a 50-67 ms build instead of 61k, 0.84M and 6.9 ms
// (bench_math many_probes/grid_build/shader/probes:10000, a Xeon core); the Vulkan
// backend keeps the grid while the spheres stay, and its lists in each chunk's buffer
// (gpu/gpu_deformer.cpp). LP_NUM_THREADS=2 probedeform bench --backend vulkan --weights
// cutoff --io none at 10,000 probes, 0.5 -> 0.25: 1M points, the call 125-131 -> 86-108
// ms; 10M points 0.99-1.01 -> 0.80-0.82 s; 1000 probes at 1M points 119 -> 74 ms, 100
// probes 91 -> 83 ms.
inline constexpr double kCellPerReach = 1.0;
inline constexpr double kShaderCellPerReach = 0.25;

// The shader's cell over the median reach for a rig of `probes` probes: kShaderCellPerReach
// up to 16,384 probes, then growing as the cube root of the count, to 0.5 at 131,072 and
// beyond, so that up to there the lists grow far slower than the probes: at 100,000 probes
// (.../grid_build/shader/probes:100000) 0.25 would list 44M (a 180 MB buffer a chunk) and
// take 0.65 s to build; 0.5 lists 8.4M in 0.15 s, this rule's 0.46 lists 10.3M (18.6
// candidates a point against 20.0) in 0.13-0.14 s.
double shader_cell_per_reach(std::size_t probes);

// A uniform grid over the probes' spheres of reach (centre c_i, radius factor · r_i), built
// per frame on the CPU; read by the CPU deformer and, flattened, by the shader.
//
// Cell size: cell_per_reach times the median reach radius factor · r_i (at 1, a sphere
// touches about 3 cells an axis, and a point's candidates are about 5 times the probes that
// reach it), grown where needed so that the grid has at most max(4096, 64 · probes) cells
// and never more than 2^24. Far-flung probes thus coarsen the grid (more candidates per
// point), never break it.
class ProbeGrid {
 public:
  // Throws InputError when a probe's centre is not finite or its radius is negative or not
  // finite. Precondition: reach_factor is finite and >= 0, cell_per_reach > 0.
  // cell_per_reach is the cell size over the median reach radius (kCellPerReach, the CPU
  // backends'; the shader takes finer cells, kShaderCellPerReach).
  ProbeGrid(std::span<const WeightProbe> probes, double reach_factor, double cell_per_reach = kCellPerReach);

  // Probe indices whose sphere may contain x, ascending (so sums over them keep the
  // brute-force order), empty outside the grid's box.
  std::span<const std::uint32_t> candidates(const Vec3& x) const;

  // Flat form: cell (ix, iy, iz) is ix + dims[0]·(iy + dims[1]·iz); its probes are
  // indices()[cell_start()[cell] .. cell_start()[cell + 1]). A point x lies in cell
  // floor((x - origin()) · inverse_cell_size()) per axis, outside when any is < 0 or >= dims
  // (a product, not a quotient: cheaper where millions of points are sorted by cell,
  // deform/grid_order.cpp; the pad covers the rounding either way).
  const Vec3& origin() const { return origin_; }
  double cell_size() const { return cell_size_; }
  double inverse_cell_size() const { return inverse_cell_size_; }
  const std::array<std::uint32_t, 3>& dims() const { return dims_; }
  std::span<const std::uint32_t> cell_start() const { return cell_start_; }  // cells + 1
  std::span<const std::uint32_t> indices() const { return indices_; }
  std::size_t max_cell_probes() const { return max_cell_probes_; }  // the longest list

  // The cell holding x, or -1 outside the grid's box (the CPU deformer sorts points by it).
  std::int64_t cell_of(const Vec3& x) const;
  // The probes of one cell, ascending. Precondition: 0 <= cell < cell count.
  std::span<const std::uint32_t> cell_probes(std::size_t cell) const {
    return std::span<const std::uint32_t>(indices_).subspan(cell_start_[cell],
                                                            cell_start_[cell + 1] - cell_start_[cell]);
  }
  std::size_t cell_count() const { return cell_start_.size() - 1; }
  // The same cells with the same lists (two frames whose spheres did not move): a point's
  // cell and candidates in one are those in the other.
  bool operator==(const ProbeGrid& other) const;
  // The ascending union of the lists of `cells` (cell_of values; -1 lists nothing): one
  // cell's own list when there is only one, else merged into `merged` (`buffer` is scratch).
  // What a block of points that may span cells needs; O(the lists' total length times the
  // number of distinct cells), no allocation once the vectors hold the longest union.
  std::span<const std::uint32_t> union_of_cells(std::span<const std::int64_t> cells, std::vector<std::uint32_t>& merged,
                                                std::vector<std::uint32_t>& buffer) const;

 private:
  Vec3 origin_ = Vec3::Zero();
  double cell_size_ = 1.0;
  double inverse_cell_size_ = 1.0;
  std::array<std::uint32_t, 3> dims_ = {0, 0, 0};
  std::vector<std::uint32_t> cell_start_ = {0};
  std::vector<std::uint32_t> indices_;
  std::size_t max_cell_probes_ = 0;
};

}  // namespace probedeform
