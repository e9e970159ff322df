#include "deform/lie_kernel.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "math/lie_compose.hpp"
#include "math/lanes.hpp"
#include "math/sym3_closed_form.hpp"

namespace probedeform::detail {

namespace {

constexpr std::size_t kB = kLieBlock;

// The ramps inverse_square_weights serves: everything but softmax needs only Σw, which
// vectorises; softmax's exp per probe and point goes through point_weights.
bool is_inverse_square(const WeightSettings& settings) {
  return settings.falloff == Falloff::Inverse && settings.power == 2.0 &&
         settings.normalisation != Normalisation::Softmax;
}

}  // namespace

struct LieKernel::Block {
  Lanes x, y, z;  // points first .. first + count - 1, then copies of the last one
  Lanes scale;  // mask times envelope
};

LieKernel::LieKernel(const DeformFrame& frame)
    : frame_(frame),
      probes_(frame.probes.size()),
      components_equal_(frame.weights.components_equal()) {
  assert(frame.blend == BlendMode::Lie);
  assert(frame.weight_probes.size() == probes_);
  for (auto* column : {&weight_x_, &weight_y_, &weight_z_, &strength_radius_, &on_centre_}) {
    column->resize(probes_);
  }
  for (auto& column : omega_) column.resize(probes_);
  for (auto& column : log_stretch_) column.resize(probes_);
  for (auto& column : displacement_) column.resize(probes_);
  for (auto& column : centre_) column.resize(probes_);
  ones_.assign(probes_, 1.0);
  for (std::size_t i = 0; i < probes_; ++i) {
    const WeightProbe& w = frame.weight_probes[i];
    weight_x_[i] = w.centre.x();
    weight_y_[i] = w.centre.y();
    weight_z_[i] = w.centre.z();
    // The same expressions, in the same order, as falloff_weights.
    const double r = w.radius;
    strength_radius_[i] = w.strength * r;
    on_centre_[i] = kOnCentreDistance * kOnCentreDistance * r * r;
    const ProbeParameters& p = frame.probes[i].parameters;
    const Sym3 y = to_sym3(p.log_stretch);
    const std::array<double, 6> y6 = {y.xx, y.yy, y.zz, y.xy, y.xz, y.yz};
    for (int k = 0; k < 3; ++k) {
      omega_[k][i] = p.omega(k);
      displacement_[k][i] = p.displacement(k);
      centre_[k][i] = p.centre(k);
    }
    for (int k = 0; k < 6; ++k) log_stretch_[k][i] = y6[k];
  }
}

LieKernel::Scratch::Scratch(const LieKernel& kernel)
    : rotation(kB, static_cast<Eigen::Index>(kernel.probes_)),
      stretch(kB, static_cast<Eigen::Index>(kernel.components_equal_ ? 0 : kernel.probes_)),
      translation(kB, static_cast<Eigen::Index>(kernel.components_equal_ ? 0 : kernel.probes_)),
      translation_abs(kB, static_cast<Eigen::Index>(kernel.probes_)),
      distances(kernel.probes_),
      weights(kernel.probes_) {}

namespace {

// Σ_i w_i v_i per lane, over the probes in order, from zero: blend()'s sums. The sum is a
// local until the end so that it stays in registers (`out` might alias w as far as the
// compiler knows).
void weighted_sum(const LieKernel::BlockWeights& w, const std::vector<double>& v,
                  LieKernel::Lanes& out) {
  LieKernel::Lanes sum = LieKernel::Lanes::Zero();
  for (Eigen::Index i = 0; i < w.cols(); ++i) sum += w.col(i) * v[static_cast<std::size_t>(i)];
  out = sum;
}

}  // namespace

// w_i = s_i r_i / d_i² (falloff_weights' inverse mode at p = 2), normalised, times the
// point's scale.
void LieKernel::inverse_square_weights(Normalisation normalisation, const Block& block,
                                       BlockWeights& w) const {
  Lanes total = Lanes::Zero();
  Lanes on_centre = Lanes::Zero();  // 1 where some d_i < 1e-12 r_i
  for (std::size_t i = 0; i < probes_; ++i) {
    const Lanes d2 = (block.x - weight_x_[i]).square() + (block.y - weight_y_[i]).square() +
                     (block.z - weight_z_[i]).square();
    const Lanes value = strength_radius_[i] * d2.inverse();
    w.col(static_cast<Eigen::Index>(i)) = value;
    total += value;
    on_centre = (d2 < on_centre_[i]).select(1.0, on_centre);
  }
  // normalise_weights: linear divides by Σw when Σw > 0, cap when Σw > 1, none never.
  // Dividing by 1 instead is exact, so one branch-free loop serves all three.
  const double limit = normalisation == Normalisation::Cap ? 1.0 : 0.0;
  const Lanes divisor = normalisation == Normalisation::None ? Lanes::Ones().eval()
                                                             : if_less(limit, total, total, 1.0);
  for (Eigen::Index i = 0; i < w.cols(); ++i) w.col(i) = w.col(i) / divisor * block.scale;
  // A point on a probe's centre takes that probe alone (the first such probe), unnormalised.
  for (std::size_t b = 0; b < kB; ++b) {
    if (on_centre[b] == 0.0) continue;
    const auto e = static_cast<Eigen::Index>(b);
    std::size_t hit = 0;
    for (std::size_t i = 0; i < probes_; ++i) {
      const double dx = block.x[e] - weight_x_[i], dy = block.y[e] - weight_y_[i],
                   dz = block.z[e] - weight_z_[i];
      if (dx * dx + dy * dy + dz * dz < on_centre_[i]) {
        hit = i;
        break;
      }
    }
    for (std::size_t i = 0; i < probes_; ++i) {
      w(e, static_cast<Eigen::Index>(i)) = (i == hit ? 1.0 : 0.0) * block.scale[e];
    }
  }
}

// Any other ramp: point_weights per point, the generic path's own call.
void LieKernel::generic_weights(const WeightSettings& settings, const Block& block,
                                Scratch& scratch, BlockWeights& w) const {
  for (Eigen::Index b = 0; b < static_cast<Eigen::Index>(kB); ++b) {
    point_weights(settings, frame_.weight_probes, Vec3(block.x[b], block.y[b], block.z[b]),
                  block.scale[b], scratch.distances, scratch.weights);
    for (std::size_t i = 0; i < probes_; ++i) {
      w(b, static_cast<Eigen::Index>(i)) = scratch.weights[i];
    }
  }
}

void LieKernel::weights(const WeightSettings& settings, const Block& block, Scratch& scratch,
                        BlockWeights& w) const {
  if (is_inverse_square(settings)) {
    inverse_square_weights(settings.normalisation, block, w);
  } else {
    generic_weights(settings, block, scratch, w);
  }
}

void LieKernel::blend_block(std::span<const double> rest, std::span<const double> mask,
                            std::size_t first, std::size_t count, Scratch& scratch,
                            std::array<Affine, kLieBlock>& maps) const {
  assert(count > 0 && count <= kB);
  Block block;
  for (std::size_t b = 0; b < kB; ++b) {
    const std::size_t i = first + std::min(b, count - 1);
    const auto e = static_cast<Eigen::Index>(b);
    block.x[e] = rest[3 * i];
    block.y[e] = rest[3 * i + 1];
    block.z[e] = rest[3 * i + 2];
    const double m = mask.empty() ? 1.0 : std::clamp(mask[i], 0.0, 1.0);
    block.scale[e] = m * frame_.weights.envelope;
  }

  // Weights per component; one set serves all three when the rig's ramps are equal.
  const WeightConfig& config = frame_.weights;
  weights(config.rotation, block, scratch, scratch.rotation);
  const BlockWeights* ws = &scratch.rotation;
  const BlockWeights* wt = &scratch.rotation;
  if (!components_equal_) {
    weights(config.stretch, block, scratch, scratch.stretch);
    weights(config.translation, block, scratch, scratch.translation);
    ws = &scratch.stretch;
    wt = &scratch.translation;
  }

  // The sums of blend(): ω̄ = Σ w ω, Ȳ = Σ w Y, t̄ = Σ w t, c̄ = Σ |w| c / Σ |w|.
  std::array<Lanes, 3> omega, displacement, centre;
  std::array<Lanes, 6> y;
  for (int k = 0; k < 3; ++k) weighted_sum(scratch.rotation, omega_[k], omega[k]);
  for (int k = 0; k < 6; ++k) weighted_sum(*ws, log_stretch_[k], y[k]);
  for (int k = 0; k < 3; ++k) weighted_sum(*wt, displacement_[k], displacement[k]);
  const BlockWeights& wt_abs = scratch.translation_abs = wt->abs();
  for (int k = 0; k < 3; ++k) weighted_sum(wt_abs, centre_[k], centre[k]);
  Lanes total;
  weighted_sum(wt_abs, ones_, total);
  for (int k = 0; k < 3; ++k) {
    const Lanes mean = centre[k] / total;
    centre[k] = if_less(0.0, total, mean, 0.0);  // any value (0) when all weights are 0
  }

  // The closed forms on whole blocks: compose_lie<Lanes>, blend()'s compose_lie per lane.
  const AffineOf<Lanes> block_maps = compose_lie<Lanes>(
      omega, Sym3Of<Lanes>{y[0], y[1], y[2], y[3], y[4], y[5]}, centre, displacement);
  for (std::size_t b = 0; b < count; ++b) {
    Affine& map = maps[b];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) map.linear(i, j) = lane(block_maps.linear[i][j], b);
      map.offset(i) = lane(block_maps.offset[i], b);
    }
  }
}

}  // namespace probedeform::detail
