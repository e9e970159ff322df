#include "deform/lie_kernel.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <iterator>
#include <optional>

#include "deform/point_scale.hpp"
#include "math/lanes.hpp"
#include "math/lie_compose.hpp"
#include "math/sym3_closed_form.hpp"

namespace probedeform::detail {

namespace {

constexpr std::size_t kB = kLieBlock;

// With a grid, a probe counts as near a block when some point of it is within
// (1 + kNearSlack) · factor · r of its centre. Beyond that every weight is exactly 0
// (cutoff: sqrt(d²) >= r; curve: sqrt(d²) / r >= the reach factor), with a margin of
// rounding far above sqrt's and the division's few ulps; inside it the probe is kept and
// point_weights decides, so the slack only costs a column now and then.
constexpr double kNearSlack = 1e-9;

// The ramps inverse_square_weights serves: everything but softmax needs only Σw, which
// vectorises; softmax's exp per probe and point goes through point_weights.
bool is_inverse_square(const WeightSettings& settings) {
  return settings.falloff == Falloff::Inverse && settings.power == 2.0 &&
         settings.normalisation != Normalisation::Softmax;
}

}  // namespace

struct LieKernel::Block {
  Lanes x, y, z;  // the block's points, then copies of the last one
  Lanes scale;    // mask times envelope
};

// Columns 0 .. count - 1 of the block's weights and sums are these probes: every probe
// (the kernel's own arrays) or, with a grid, those near the block (the Scratch's copies).
struct LieKernel::ProbeSet {
  std::size_t count = 0;
  std::span<const WeightProbe> weight_probes;  // for point_weights
  const double *weight_x = nullptr, *weight_y = nullptr, *weight_z = nullptr;
  const double *strength_radius = nullptr, *on_centre = nullptr;  // inverse square only
  std::array<const double*, 3> omega{}, displacement{}, centre{};
  std::array<const double*, 6> log_stretch{};
  const std::uint8_t* lanes = nullptr;  // with a grid: bit b for lane b in the probe's reach
};

LieKernel::LieKernel(const DeformFrame& frame, const ProbeGrid* grid)
    : frame_(frame),
      grid_(grid),
      probes_(frame.probes.size()),
      columns_(probes_),
      components_equal_(frame.weights.components_equal()) {
  assert(frame.blend == BlendMode::Lie);
  assert(frame.weight_probes.size() == probes_);
  for (auto* column : {&weight_x_, &weight_y_, &weight_z_, &strength_radius_, &on_centre_}) {
    column->resize(probes_);
  }
  if (grid_ != nullptr) {
    const std::optional<double> factor = reach_factor(frame.weights);
    assert(factor.has_value());
    columns_ = std::min(probes_, kB * grid_->max_cell_probes());
    reach2_.resize(probes_);
    for (std::size_t i = 0; i < probes_; ++i) {
      const double reach = (1.0 + kNearSlack) * *factor * frame.weight_probes[i].radius;
      reach2_[i] = reach * reach;
    }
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
    : rotation(kB, static_cast<Eigen::Index>(kernel.columns_)),
      stretch(kB, static_cast<Eigen::Index>(kernel.components_equal_ ? 0 : kernel.columns_)),
      translation(kB, static_cast<Eigen::Index>(kernel.components_equal_ ? 0 : kernel.columns_)),
      translation_abs(kB, static_cast<Eigen::Index>(kernel.columns_)),
      distances(kernel.columns_),
      weights(kernel.columns_) {
  if (kernel.grid_ == nullptr) return;
  for (auto* list : {&union_probes, &merged, &near}) list->reserve(kernel.columns_);
  near_lanes.reserve(kernel.columns_);
  near_weight_probes.resize(kernel.columns_);
  lane_columns.resize(kernel.columns_);
  lane_probes.resize(kernel.columns_);
  for (auto* columns : {&omega, &displacement, &centre}) {
    for (auto& column : *columns) column.resize(kernel.columns_);
  }
  for (auto& column : log_stretch) column.resize(kernel.columns_);
}

LieKernel::ProbeSet LieKernel::all_probes() const {
  ProbeSet set;
  set.count = probes_;
  set.weight_probes = frame_.weight_probes;
  set.weight_x = weight_x_.data();
  set.weight_y = weight_y_.data();
  set.weight_z = weight_z_.data();
  set.strength_radius = strength_radius_.data();
  set.on_centre = on_centre_.data();
  for (std::size_t k = 0; k < 3; ++k) {
    set.omega[k] = omega_[k].data();
    set.displacement[k] = displacement_[k].data();
    set.centre[k] = centre_[k].data();
  }
  for (std::size_t k = 0; k < 6; ++k) set.log_stretch[k] = log_stretch_[k].data();
  return set;
}

// The probes near the block's first `count` points: the ascending union of their cells'
// lists, less the probes whose grown sphere of reach holds none of the block's points
// (the padding lanes copy the last point, so they add nothing), gathered.
LieKernel::ProbeSet LieKernel::near_probes(const Block& block, std::size_t count, Scratch& scratch) const {
  // The union; the points of a block usually share one cell, whose list is then used as is.
  std::array<std::int64_t, kB> cells{};
  for (std::size_t b = 0; b < count; ++b) {
    const auto e = static_cast<Eigen::Index>(b);
    cells[b] = grid_->cell_of(Vec3(block.x[e], block.y[e], block.z[e]));
  }
  const std::span<const std::uint32_t> candidates =
      grid_->union_of_cells(std::span(cells).first(count), scratch.union_probes, scratch.merged);
  assert(candidates.size() <= columns_);

  // Near: some lane within the grown reach (whole blocks, as inverse_square_weights).
  // Branch-free, as generic_weights' per-lane lists.
  static_assert(kB <= 8, "near_lanes holds one bit a lane");
  scratch.near.resize(candidates.size());
  scratch.near_lanes.resize(candidates.size());
  std::size_t near = 0;
  for (const std::uint32_t i : candidates) {
    const Lanes d2 =
        (block.x - weight_x_[i]).square() + (block.y - weight_y_[i]).square() + (block.z - weight_z_[i]).square();
    const auto inside = d2 < reach2_[i];
    unsigned lanes = 0;
    for (std::size_t b = 0; b < kB; ++b) {
      lanes |= static_cast<unsigned>(inside[static_cast<Eigen::Index>(b)]) << b;
    }
    scratch.near[near] = i;
    scratch.near_lanes[near] = static_cast<std::uint8_t>(lanes);
    near += lanes != 0 ? 1 : 0;
  }
  scratch.near.resize(near);
  scratch.near_lanes.resize(near);

  ProbeSet set;
  set.count = scratch.near.size();
  for (std::size_t k = 0; k < set.count; ++k) {
    const std::uint32_t i = scratch.near[k];
    scratch.near_weight_probes[k] = frame_.weight_probes[i];
    for (std::size_t a = 0; a < 3; ++a) {
      scratch.omega[a][k] = omega_[a][i];
      scratch.displacement[a][k] = displacement_[a][i];
      scratch.centre[a][k] = centre_[a][i];
    }
    for (std::size_t a = 0; a < 6; ++a) scratch.log_stretch[a][k] = log_stretch_[a][i];
  }
  set.weight_probes = std::span<const WeightProbe>(scratch.near_weight_probes).first(set.count);
  for (std::size_t k = 0; k < 3; ++k) {
    set.omega[k] = scratch.omega[k].data();
    set.displacement[k] = scratch.displacement[k].data();
    set.centre[k] = scratch.centre[k].data();
  }
  for (std::size_t k = 0; k < 6; ++k) set.log_stretch[k] = scratch.log_stretch[k].data();
  set.lanes = scratch.near_lanes.data();
  return set;  // no inverse-square columns: a grid means a bounded reach, never inverse
}

namespace {

// Σ_i w_i v_i per lane, over the first `count` columns in order, from zero: blend()'s sums.
// The sum is a local until the end so that it stays in registers (`out` might alias w as
// far as the compiler knows).
void weighted_sum(const LieKernel::BlockWeights& w, const double* v, std::size_t count, LieKernel::Lanes& out) {
  LieKernel::Lanes sum = LieKernel::Lanes::Zero();
  for (std::size_t i = 0; i < count; ++i) sum += w.col(static_cast<Eigen::Index>(i)) * v[i];
  out = sum;
}

}  // namespace

// w_i = s_i r_i / d_i² (falloff_weights' inverse mode at p = 2), normalised, times the
// point's scale.
void LieKernel::inverse_square_weights(Normalisation normalisation, const ProbeSet& probes, const Block& block,
                                       BlockWeights& w) const {
  const std::size_t n = probes.count;
  Lanes total = Lanes::Zero();
  Lanes on_centre = Lanes::Zero();  // 1 where some d_i < 1e-12 r_i
  for (std::size_t i = 0; i < n; ++i) {
    const Lanes d2 = (block.x - probes.weight_x[i]).square() + (block.y - probes.weight_y[i]).square() +
                     (block.z - probes.weight_z[i]).square();
    const Lanes value = probes.strength_radius[i] * d2.inverse();
    w.col(static_cast<Eigen::Index>(i)) = value;
    total += value;
    on_centre = (d2 < probes.on_centre[i]).select(1.0, on_centre);
  }
  // normalise_weights: linear divides by Σw when Σw > 0, cap when Σw > 1, none never.
  // Dividing by 1 instead is exact, so one branch-free loop serves all three.
  const double limit = normalisation == Normalisation::Cap ? 1.0 : 0.0;
  const Lanes divisor = normalisation == Normalisation::None ? Lanes::Ones().eval() : if_less(limit, total, total, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    w.col(c) = w.col(c) / divisor * block.scale;
  }
  // A point on a probe's centre takes that probe alone (the first such probe), unnormalised.
  for (std::size_t b = 0; b < kB; ++b) {
    if (on_centre[b] == 0.0) continue;
    const auto e = static_cast<Eigen::Index>(b);
    std::size_t hit = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = block.x[e] - probes.weight_x[i], dy = block.y[e] - probes.weight_y[i],
                   dz = block.z[e] - probes.weight_z[i];
      if (dx * dx + dy * dy + dz * dz < probes.on_centre[i]) {
        hit = i;
        break;
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      w(e, static_cast<Eigen::Index>(i)) = (i == hit ? 1.0 : 0.0) * block.scale[e];
    }
  }
}

// Any other ramp: point_weights per point, the generic path's own call. With a grid, over
// the probes whose reach holds the point, the lane's other columns 0: the weights left out
// are exactly 0 and Σw adds the same terms in the same order.
void LieKernel::generic_weights(const WeightSettings& settings, const ProbeSet& probes, const Block& block,
                                Scratch& scratch, BlockWeights& w) const {
  const std::size_t n = probes.count;
  for (Eigen::Index b = 0; b < static_cast<Eigen::Index>(kB); ++b) {
    const Vec3 x(block.x[b], block.y[b], block.z[b]);
    if (probes.lanes == nullptr) {
      const std::span<double> weights = std::span<double>(scratch.weights).first(n);
      point_weights(settings, probes.weight_probes, x, block.scale[b], std::span<double>(scratch.distances).first(n),
                    weights);
      for (std::size_t i = 0; i < n; ++i) w(b, static_cast<Eigen::Index>(i)) = weights[i];
      continue;
    }
    // Branch-free: which probes reach which lane is as good as random to the predictor.
    std::size_t m = 0;
    for (std::size_t k = 0; k < n; ++k) {
      scratch.lane_columns[m] = static_cast<std::uint32_t>(k);
      m += probes.lanes[k] >> b & 1u;
    }
    for (std::size_t j = 0; j < m; ++j) {
      scratch.lane_probes[j] = probes.weight_probes[scratch.lane_columns[j]];
    }
    const std::span<double> weights = std::span<double>(scratch.weights).first(m);
    point_weights(settings, std::span<const WeightProbe>(scratch.lane_probes).first(m), x, block.scale[b],
                  std::span<double>(scratch.distances).first(m), weights);
    w.row(b).head(static_cast<Eigen::Index>(n)).setZero();
    for (std::size_t j = 0; j < m; ++j) w(b, scratch.lane_columns[j]) = weights[j];
  }
}

void LieKernel::weights(const WeightSettings& settings, const ProbeSet& probes, const Block& block, Scratch& scratch,
                        BlockWeights& w) const {
  if (is_inverse_square(settings)) {
    assert(probes.strength_radius != nullptr);
    inverse_square_weights(settings.normalisation, probes, block, w);
  } else {
    generic_weights(settings, probes, block, scratch, w);
  }
}

void LieKernel::blend_block(std::span<const double> rest, std::span<const double> mask,
                            std::span<const std::size_t> points, Scratch& scratch, std::array<Affine, kLieBlock>& maps,
                            std::array<Mat3, kLieBlock>* rotations) const {
  const std::size_t count = points.size();
  assert(count > 0 && count <= kB);
  Block block;
  for (std::size_t b = 0; b < kB; ++b) {
    const std::size_t i = points[std::min(b, count - 1)];
    const auto e = static_cast<Eigen::Index>(b);
    block.x[e] = rest[3 * i];
    block.y[e] = rest[3 * i + 1];
    block.z[e] = rest[3 * i + 2];
    block.scale[e] = point_scale(frame_, mask, i);
  }
  const ProbeSet probes = grid_ == nullptr ? all_probes() : near_probes(block, count, scratch);
  const std::size_t n = probes.count;

  // Weights per component; one set serves all three when the rig's ramps are equal.
  const WeightConfig& config = frame_.weights;
  weights(config.rotation, probes, block, scratch, scratch.rotation);
  const BlockWeights* ws = &scratch.rotation;
  const BlockWeights* wt = &scratch.rotation;
  if (!components_equal_) {
    weights(config.stretch, probes, block, scratch, scratch.stretch);
    weights(config.translation, probes, block, scratch, scratch.translation);
    ws = &scratch.stretch;
    wt = &scratch.translation;
  }

  // The sums of blend(): ω̄ = Σ w ω, Ȳ = Σ w Y, t̄ = Σ w t, c̄ = Σ |w| c / Σ |w|.
  std::array<Lanes, 3> omega, displacement, centre;
  std::array<Lanes, 6> y;
  for (std::size_t k = 0; k < 3; ++k) weighted_sum(scratch.rotation, probes.omega[k], n, omega[k]);
  for (std::size_t k = 0; k < 6; ++k) weighted_sum(*ws, probes.log_stretch[k], n, y[k]);
  for (std::size_t k = 0; k < 3; ++k) {
    weighted_sum(*wt, probes.displacement[k], n, displacement[k]);
  }
  const auto columns = static_cast<Eigen::Index>(n);
  scratch.translation_abs.leftCols(columns) = wt->leftCols(columns).abs();
  const BlockWeights& wt_abs = scratch.translation_abs;
  for (std::size_t k = 0; k < 3; ++k) weighted_sum(wt_abs, probes.centre[k], n, centre[k]);
  Lanes total;
  weighted_sum(wt_abs, ones_.data(), n, total);
  for (std::size_t k = 0; k < 3; ++k) {
    const Lanes mean = centre[k] / total;
    centre[k] = if_less(0.0, total, mean, 0.0);  // any value (0) when all weights are 0
  }

  // The closed forms on whole blocks: compose_lie<Lanes>, blend()'s compose_lie per lane.
  const AffineOf<Lanes> block_maps =
      compose_lie<Lanes>(omega, Sym3Of<Lanes>{y[0], y[1], y[2], y[3], y[4], y[5]}, centre, displacement);
  for (std::size_t b = 0; b < count; ++b) {
    Affine& map = maps[b];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) map.linear(i, j) = lane(block_maps.linear[i][j], b);
      map.offset(i) = lane(block_maps.offset[i], b);
    }
  }
  if (rotations == nullptr) return;
  // The same closed form as compose_lie's rotation factor, so R_J is the one inside J.
  const Mat3Of<Lanes> r = exp_so3_closed_form(omega[0], omega[1], omega[2]);
  for (std::size_t b = 0; b < count; ++b) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) (*rotations)[b](i, j) = lane(r[i][j], b);
    }
  }
}

}  // namespace probedeform::detail
