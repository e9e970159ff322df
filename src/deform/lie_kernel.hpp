#pragma once
// The fast path of deform_points and add_motion_velocity for the lie blend (math.md "Blend
// modes", lie; Kaji & Liu 2014, section 3.4): the weights and the blended maps of a block of
// points at a time.
//
// vertex_deformer.cpp chooses it once, at its entry points, when the frame's blend is lie.
// The generic path (point_weights then blend(), one point at a time) stays for every other
// mode and is this kernel's scalar reference: the kernel forms the same sums in the same
// order and shares detail::compose_lie with blend(), so the two agree to the last bit
// (tests/deform/lie_kernel_test.cpp holds them to 1e-12 relative on random rigs, with every
// falloff and normalisation, separate component weights, the mask and the envelope).
//
// What makes it fast (bench/cpu_deform, 1M points, 8 probes, one core, best of 15: from
// 3.7M to 8.5M points/s; 2700 to 1480 instructions a point):
//  - the probes' data is copied once per call into structure of arrays: weight centre, s·r
//    and the on-centre distance; ω (3), Y (6 unique entries), t (3), c (3);
//  - everything runs on blocks of kLieBlock points, one SSE2 lane each (math/lanes.hpp):
//    the weights, the 15 sums over the probes (accumulated in registers) and the
//    arithmetic of the closed forms, which are templates that the scalar API instantiates
//    with double; only the libm calls go lane by lane, back to back, so that the processor
//    overlaps them instead of waiting on one chain of them per point;
//  - inverse weights of power 2 (the default) take one division and no sqrt or pow;
//    other falloffs and softmax call point_weights per point, exactly as the generic path;
//  - per point, the closed forms cost one acos, two sincos, two exp, two expm1 and two sqrt.
// Many probes: where the weights reach a bounded distance (cutoff, curve; see
// weights/probe_grid.hpp) the caller passes a ProbeGrid, and a block visits only the probes
// near it: the ascending union of its points' cells' lists, then those whose sphere of
// reach (grown by 1e-9, kNearSlack) holds one of the block's points, checked on whole
// blocks. Their data is gathered into the Scratch's structure of arrays and the sums run
// over those columns alone; each point's weights come from point_weights over the probes
// whose reach holds that point (about 8 in bench_math's many_probes rows; the block as a
// whole sees two to three times that), the other columns of its lane 0. Every probe left
// out has weight exactly 0 at every point of the block, and the columns keep the probes'
// order, so the sums add the same nonzero terms in the same order as over all probes: the
// same result. A block is cheapest when its points are close together: vertex_deformer.cpp
// hands them over sorted by cell and, within a cell, along a Z-order curve. (bench_math
// many_probes, cutoff, 200k points, one core of a shared machine, points per CPU second,
// best of 3 or 4, over several runs: 8 probes all in reach 2.6M to 3.4M; 10,000 probes
// with about 8 in reach, 1.4M to 1.9M by the grid (1.7 to 1.9 times slower), 8k to 14k
// by brute force.)
// Baseline x86-64 only (SSE2, 2 doubles a vector). AVX2 would double the width of the
// vector part (a little over half of the time; the libm calls, about 40%, stay scalar) but
// needs a -march the library does not assume. A build with FMA (-mfma contracts a*b + c)
// may round the scalar and block forms differently: it keeps the 1e-12 contract, not the
// last bit. It allocates per kernel (one per call) and per Scratch (one per TBB task; with a
// grid, sized to the longest union a block can see, at most kLieBlock cells' lists), never
// per point or per block.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "deform/deform_frame.hpp"
#include "math/lanes.hpp"
#include "math/types.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform::detail {

// Points per block: one value per lane of math/lanes.hpp's Lanes.
inline constexpr std::size_t kLieBlock = kLanes;

class LieKernel {
 public:
  // Copies the probes of `frame` (frame.blend must be Lie); keeps a reference to `frame`
  // for its weight settings, so `frame` must outlive the kernel. With a `grid` (built over
  // frame.weight_probes with reach_factor(frame.weights), which must be bounded; it too
  // must outlive the kernel) a block visits only the probes near it.
  explicit LieKernel(const DeformFrame& frame, const ProbeGrid* grid = nullptr);

  using Lanes = detail::Lanes;  // one value per point of a block
  // One block's weights of one component: column k for the block's k-th probe.
  using BlockWeights = Eigen::Array<double, kLieBlock, Eigen::Dynamic>;

  // Per-task scratch: one block's weights, per component, and with a grid the block's
  // probes (indices and data, structure of arrays).
  class Scratch {
   public:
    explicit Scratch(const LieKernel& kernel);

   private:
    friend class LieKernel;
    BlockWeights rotation, stretch, translation;
    BlockWeights translation_abs;            // |w| of the translation weights, for c̄
    std::vector<double> distances, weights;  // probes: point_weights' scratch
    // With a grid: the union of the block's cells' lists, a merge buffer, the probes near
    // the block (ascending) and their data.
    std::vector<std::uint32_t> union_probes, merged, near;
    std::vector<std::uint8_t> near_lanes;  // per near probe: bit b for lane b in its reach
    std::vector<WeightProbe> near_weight_probes;
    std::vector<std::uint32_t> lane_columns;  // one lane's probes in reach: their columns
    std::vector<WeightProbe> lane_probes;     // and their data
    std::array<std::vector<double>, 3> omega, displacement, centre;
    std::array<std::vector<double>, 6> log_stretch;
  };

  // The blended maps x -> J x + offset of the points rest[3 points[b] ..] (3N interleaved),
  // b < points.size(), weighted with `mask` (N values, or empty) and the frame's envelope,
  // into maps[0 .. points.size() - 1]. Precondition: 0 < points.size() <= kLieBlock.
  // With `rotations`, also each map's rotation exp([ω̄]x), the factor of J = exp([ω̄]x) exp(Ȳ).
  void blend_block(std::span<const double> rest, std::span<const double> mask, std::span<const std::size_t> points,
                   Scratch& scratch, std::array<Affine, kLieBlock>& maps,
                   std::array<Mat3, kLieBlock>* rotations = nullptr) const;

 private:
  struct Block;     // one block's points, as structure of arrays
  struct ProbeSet;  // the probes a block's weights and sums run over, as structure of arrays
  ProbeSet all_probes() const;
  ProbeSet near_probes(const Block& block, std::size_t count, Scratch& scratch) const;
  void weights(const WeightSettings& settings, const ProbeSet& probes, const Block& block, Scratch& scratch,
               BlockWeights& w) const;
  void inverse_square_weights(Normalisation normalisation, const ProbeSet& probes, const Block& block,
                              BlockWeights& w) const;
  void generic_weights(const WeightSettings& settings, const ProbeSet& probes, const Block& block, Scratch& scratch,
                       BlockWeights& w) const;

  const DeformFrame& frame_;
  const ProbeGrid* grid_;
  std::size_t probes_;
  std::size_t columns_;  // weight columns a block may need: probes_, or with a grid the
                         // longest union of kLieBlock cells' lists
  bool components_equal_;
  // Weights: centre, s·r and (1e-12 r)², the squared on-centre distance; with a grid, the
  // squared reach (1 + kNearSlack) · factor · r beyond which every weight is 0.
  std::vector<double> weight_x_, weight_y_, weight_z_, strength_radius_, on_centre_, reach2_;
  // Blend: ω, Y's xx yy zz xy xz yz, t, c.
  std::array<std::vector<double>, 3> omega_;
  std::array<std::vector<double>, 6> log_stretch_;
  std::array<std::vector<double>, 3> displacement_, centre_;
  std::vector<double> ones_;  // Σ |w_i| · 1 is Σ |w_i|, exactly
};

}  // namespace probedeform::detail
