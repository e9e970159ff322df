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
// Baseline x86-64 only (SSE2, 2 doubles a vector). AVX2 would double the width of the
// vector part (a little over half of the time; the libm calls, about 40%, stay scalar) but
// needs a -march the library does not assume. A build with FMA (-mfma contracts a*b + c)
// may round the scalar and block forms differently: it keeps the 1e-12 contract, not the
// last bit. It allocates per kernel (one per call) and per Scratch (one per TBB task),
// never per point.
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "deform/deform_frame.hpp"
#include "math/lanes.hpp"
#include "math/types.hpp"

namespace probedeform::detail {

// Points per block: one value per lane of math/lanes.hpp's Lanes.
inline constexpr std::size_t kLieBlock = kLanes;

class LieKernel {
 public:
  // Copies the probes of `frame` (frame.blend must be Lie); keeps a reference to `frame`
  // for its weight settings, so `frame` must outlive the kernel.
  explicit LieKernel(const DeformFrame& frame);

  using Lanes = detail::Lanes;  // one value per point of a block
  // One block's weights of one component: column i for probe i.
  using BlockWeights = Eigen::Array<double, kLieBlock, Eigen::Dynamic>;

  // Per-task scratch: one block's weights, per component.
  class Scratch {
   public:
    explicit Scratch(const LieKernel& kernel);

   private:
    friend class LieKernel;
    BlockWeights rotation, stretch, translation;
    BlockWeights translation_abs;  // |w| of the translation weights, for c̄
    std::vector<double> distances, weights;  // probes: point_weights' scratch
  };

  // The blended maps x -> J x + offset of points first .. first + count - 1 of `rest` (3N
  // interleaved), weighted with `mask` (N values, or empty) and the frame's envelope, into
  // maps[0 .. count - 1]. Precondition: 0 < count <= kLieBlock.
  void blend_block(std::span<const double> rest, std::span<const double> mask, std::size_t first,
                   std::size_t count, Scratch& scratch,
                   std::array<Affine, kLieBlock>& maps) const;

 private:
  struct Block;  // one block's points, as structure of arrays
  void weights(const WeightSettings& settings, const Block& block, Scratch& scratch,
               BlockWeights& w) const;
  void inverse_square_weights(Normalisation normalisation, const Block& block,
                              BlockWeights& w) const;
  void generic_weights(const WeightSettings& settings, const Block& block, Scratch& scratch,
                       BlockWeights& w) const;

  const DeformFrame& frame_;
  std::size_t probes_;
  bool components_equal_;
  // Weights: centre, s·r and (1e-12 r)², the squared on-centre distance.
  std::vector<double> weight_x_, weight_y_, weight_z_, strength_radius_, on_centre_;
  // Blend: ω, Y's xx yy zz xy xz yz, t, c.
  std::array<std::vector<double>, 3> omega_;
  std::array<std::vector<double>, 6> log_stretch_;
  std::array<std::vector<double>, 3> displacement_, centre_;
  std::vector<double> ones_;  // Σ |w_i| · 1 is Σ |w_i|, exactly
};

}  // namespace probedeform::detail
