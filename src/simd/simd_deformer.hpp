#pragma once
// The vertex deformer in native float32 on the CPU's vector units (`--backend simd`): the
// same work, and the same signature, as deform_points / add_motion_velocity of
// deform/vertex_deformer.hpp (the double-precision reference), for the lie blend
// (math.md "Blend modes", lie; Kaji & Liu 2014, section 3.4).
//
// What it computes: the whole lie contract of the GPU path (shaders/deform_points.comp),
// with the same float algorithms (shaders/scalar.glsl, so3.glsl, sym3.glsl, weights.glsl):
// every falloff (inverse at any power, cutoff, curve) and normalisation (linear, cap, none,
// softmax), separate rotation / stretch / translation ramps, the mask and the envelope,
// the inverse falloff's on-centre rule, vectors (v -> J v), normals (J^-T n scaled back to its length)
// and --velocity-from-motion; and where PointBuffers asks for them, J and R_J (exp([ω̄]x)) of
// each point for the attribute rules (simd_jacobian_kernel.inc), widened to double, or as
// they are, float columns (PointBuffers::float_maps: the float splat rules' input; written
// by the kernel itself on the brute-force path, rounded from double maps on the grid path
// and for the far points the reference takes).
//
// Other blend modes run the double-precision reference (probedeform::deform_points)
// instead: blends(mode) says which, and the CLI says so once on stderr.
//
// How (simd_kernel.inc): points in blocks of kBlock = 16, converted to float structure of
// arrays; per block the weights of each probe (one float vector per probe and component,
// in per-task scratch), the 16 sums over the probes, then the closed forms (Rodrigues,
// Smith's eigenvalues and the divided-difference exp of a symmetric matrix) on whole
// vectors; J and the offset are applied in float and written back as doubles. Both
// cores through tbb::parallel_for over chunks of points; nothing is allocated per point
// (per call: the probes' records; per chunk: the weights' scratch).
//
// With a probe grid (weights/probe_grid.hpp): where every ramp's reach is bounded (cutoff,
// curve; not softmax, not inverse) and there are at least 80 probes, one grid per call. The
// points are visited in grid order (by cell, then by octant of the cell: one counting sort,
// O(N + cells), kept from the last call where no point's key changed, deform/
// grid_order.hpp); their arrays are first staged in the sort's partition and the results
// copied back, in streams (deform/grid_staging.hpp), so that the visit reads and writes
// within one bucket's stretch of memory. Chunks and blocks of 16 are consecutive runs of
// grid order, a block never spanning two cells, and the kernel (DeformBlock: the block's
// points gathered by their staged positions, the results written back to them) loops over
// the block's cell's list only, its records gathered once per run of blocks in the cell
// (the grid's pad covers float's rounding, as for the GPU). The kernel then drops, per
// vector of lanes, the probes none of whose lanes is within the grown reach (float
// |x - c|² against ProbeRecord::reach2, with KernelFrame::reach_filter) and runs the
// weights and the sums over the rest. A probe left out thus weighs exactly 0 in float at
// every lane, and the lists are ascending, so the sums add the same nonzero terms in the
// same order as over every probe; but the origins are the cells' centres, not the rig's, so
// the result is not bit for bit the brute force's (both within the accuracy below).
// --velocity-from-motion: grid order by the first frame's grid, each frame's candidates
// from its own (both frames must qualify); where the spheres moved, a block (still within
// one cell of the first frame's grid) takes, per frame, the union of its points' cells'
// lists less the probes whose reach misses its bounding box.
//
// Accuracy: float32 relative to a local origin o (deform/float_origin.hpp: the centre of
// the rig's probes; with the grid, the centre of the point's cell), with the probes'
// positions prepared in double relative to o and then rounded (as the GPU path,
// gpu/gpu_deformer.hpp), so the error is about 1e-7 of the rig's extent and of the
// point's distance from the probes (tests/simd/simd_deformer_test.cpp holds it to 2e-6 of
// the cloud's extent on random rigs, and on a 2197-probe lattice with the grid). o
// depends on the rig alone, and each lane of the kernel on its own point alone, so a
// point's result is the same whatever the other points of the call, their order, the
// chunks and the threads: the same bytes on every run.
//
// Points it does not blend (deform/point_isolation.hpp): a point with a NaN or infinite
// coordinate, one of magnitude 2^60 or more, or a NaN mask value is found in the kernel's
// own loads (a few integer operations a block), its lane given the origin's input, and its
// results not stored: its position is its rest position, its vectors, normals and
// velocity stay; the call then hands the far ones to the double reference
// (finish_float_deform). A non-finite result of any other point is counted in the stores
// and named by finish_float_deform (NonFinitePointError).
//
// Speed (bench/simd_deform: 10M points, 8 probes, lie, inverse weights; a 2-core Zen 5 VM
// shared with other jobs, load ~6, best of 3): one thread avx512 55M points/s (about 80M
// per CPU-second), avx2 28M, baseline 9.1M; the double reference 5.2M in the same run. The
// fixed part per point (closed forms, conversions) is ~85% of it at 8 probes; each probe adds
// ~0.35 ns a point. Blocks of 32 (two AVX-512 vectors in flight) measured no faster.
// Many probes (bench/simd_deform reach/...: lie, cutoff p = 2 linear, avx512, one thread,
// CPU time, median of 3, two runs): 8 probes all in reach (brute force) 11.4-12.0 ms at 1M
// points; 10,000 probes in a jittered lattice, ~8 in reach, with the grid, points in random
// memory order, 38.0-38.1 ms where the cloud is the last call's (3.2-3.3x), 43.5-44.8 ms
// where every call's points differ (the sort again); 10M points 314-334 ms (one call; 930
// ms before the staging). A block of 16 points is reached by about twice the probes that
// reach one point (block_reach), so the kernel alone is ~1.7x the 8-probe call; the rest is
// the staging, the grid, the keys and the records' gathers.
//
// Runtime dispatch: the kernel is compiled three times, for x86-64 baseline (SSE2), AVX2 +
// FMA and AVX-512, into separate namespaces; the best one the CPU (and its operating
// system) supports is chosen once, with __builtin_cpu_supports, so the same binary runs on
// any x86-64. PROBEDEFORM_SIMD=baseline|avx2|avx512 in the environment asks for a lower one
// (an unsupported or unknown value is ignored). On other architectures only the baseline
// kernel is built (4-lane generic vectors), and it is the one supported.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "deform/deform_frame.hpp"
#include "deform/grid_order.hpp"
#include "deform/point_isolation.hpp"
#include "deform/vertex_deformer.hpp"
#include "util/huge_page_allocator.hpp"
#include "util/kept_buffers.hpp"
#include "weights/kept_probe_grid.hpp"

namespace probedeform::simd {

// The instruction sets the kernel is compiled for, slowest first.
enum class Isa { Baseline, Avx2, Avx512 };

std::string_view isa_name(Isa isa);  // "baseline", "avx2", "avx512"
bool isa_supported(Isa isa);         // by this CPU and its operating system
Isa best_isa();                      // the fastest supported (the environment's, if lower)

class SimdDeformer {
 public:
  SimdDeformer();                  // best_isa()
  explicit SimdDeformer(Isa isa);  // precondition: isa_supported(isa)
  // How the probes near a point are found (vertex_deformer.hpp probedeform::detail::ProbeSearch; tests and
  // benchmarks): Automatic (the default) takes the grid where the reach is bounded and there
  // are at least 80 probes (kGridMinProbes), Grid wherever the reach is bounded, BruteForce never.
  SimdDeformer(Isa isa, probedeform::detail::ProbeSearch search);  // precondition: isa_supported(isa)

  Isa isa() const { return isa_; }
  // "simd (avx512, 2 threads)".
  std::string description() const;
  // True for the modes this backend blends itself (lie); the others take the CPU reference.
  static bool blends(BlendMode mode);

  // As probedeform::deform_points (vertex_deformer.hpp), in float32, with the points
  // isolated as point_isolation.hpp says: what was left unchanged or computed in double.
  // Throws NonFinitePointError for a point whose result is not finite.
  IsolatedPoints deform_points(const DeformFrame& frame, const PointBuffers& points) const;
  // As probedeform::add_motion_velocity, in float32, likewise.
  IsolatedPoints add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                     std::span<const double> rest, std::span<const double> mask,
                                     std::span<double> velocity) const;

 private:
  // The kernel's velocity increments added to `velocity`, what it counted.
  FloatCensus add_velocity_increments(const DeformFrame& before, const DeformFrame& after, double fps,
                                      std::span<const double> rest, std::span<const double> mask,
                                      std::span<double> velocity) const;

  Isa isa_;
  probedeform::detail::ProbeSearch search_ = probedeform::detail::ProbeSearch::Automatic;
  // The grid path's buffers, frame to frame: the points' grid order, and the arrays staged
  // in its partition (deform/grid_staging.hpp).
  struct GridBuffers {
    PointGridOrder order;
    std::vector<HugePageVector<double>> staged;
  };
  mutable KeptBuffers<GridBuffers> grid_buffers_;
  mutable KeptProbeGrid kept_grid_;  // the last call's grid, while the spheres stay
};

// One-off calls with best_isa().
IsolatedPoints deform_points(const DeformFrame& frame, const PointBuffers& points);
IsolatedPoints add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                   std::span<const double> rest, std::span<const double> mask,
                                   std::span<double> velocity);

namespace detail {
// Every ISA this machine supports, slowest first (for tests and benchmarks that force each).
std::span<const Isa> supported_isas();
}  // namespace detail

}  // namespace probedeform::simd
