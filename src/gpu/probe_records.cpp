#include "gpu/probe_records.hpp"

#include <cassert>

#include "math/sym3_closed_form.hpp"
#include "weights/point_weights.hpp"

namespace probedeform::gpu {

namespace {

const WeightSettings& ramp(const WeightConfig& weights, int component) {
  return component == 0 ? weights.rotation : component == 1 ? weights.stretch : weights.translation;
}

void put_vec3(std::span<float> record, uint at, const Vec3& v) {
  for (int k = 0; k < 3; ++k) record[at + k] = static_cast<float>(v(k));
}

// xx, yy, zz, xy, xz, yz.
void put_sym3(std::span<float> record, uint at, const Mat3& m) {
  const Sym3 s = to_sym3(m);
  const double entries[6] = {s.xx, s.yy, s.zz, s.xy, s.xz, s.yz};
  for (int k = 0; k < 6; ++k) record[at + k] = static_cast<float>(entries[k]);
}

// Rows 0..rows-1 of m, row-major.
template <class M>
void put_rows(std::span<float> record, uint at, const M& m, int rows) {
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < m.cols(); ++j) record[at + i * m.cols() + j] = static_cast<float>(m(i, j));
  }
}

void put_quaternion(std::span<float> record, uint at, const Quaternion& q) {
  const double entries[4] = {q.x(), q.y(), q.z(), q.w()};
  for (int k = 0; k < 4; ++k) record[at + k] = static_cast<float>(entries[k]);
}

void write_record(BlendMode mode, const BlendProbe& probe, const WeightProbe& weight, const Vec3& origin,
                  std::span<float> record) {
  const ProbeParameters& p = probe.parameters;
  const Vec3 centre = p.centre - origin;
  put_vec3(record, kProbeCentre, weight.centre - origin);
  record[kProbeRadius] = static_cast<float>(weight.radius);
  record[kProbeStrength] = static_cast<float>(weight.strength);
  // The same expressions as falloff_weights.
  record[kProbeStrengthRadius] = static_cast<float>(weight.strength * weight.radius);
  record[kProbeOnCentre] = static_cast<float>(kOnCentreDistance * kOnCentreDistance * weight.radius * weight.radius);
  put_vec3(record, kProbeDisplacement, p.displacement);
  const bool stretch_minus_identity = mode == BlendMode::Quat || mode == BlendMode::Dq;
  put_sym3(record, kProbeStretch, stretch_minus_identity ? Mat3(probe.stretch - Mat3::Identity()) : p.log_stretch);
  assert(weight.centre == p.centre);

  const uint data = kProbeModeData;
  switch (mode) {
    case BlendMode::Lie:
      put_vec3(record, data, p.omega);
      break;
    case BlendMode::LieOrigin:
      put_vec3(record, data, p.omega);
      put_vec3(record, data + 3, probe.offset);  // world coordinates
      break;
    case BlendMode::Se3:
      put_vec3(record, data, probe.twist.omega);
      put_vec3(record, data + 3, probe.twist.u + probe.twist.omega.cross(origin));
      break;
    case BlendMode::Log3:
      put_rows(record, data, probe.log_linear, 3);
      break;
    case BlendMode::Log4: {
      Mat4 log = probe.log_transform;
      log.block<3, 1>(0, 3) += log.block<3, 3>(0, 0) * origin;
      put_rows(record, data, log, 3);
      break;
    }
    case BlendMode::Quat:
      put_quaternion(record, data, probe.rotation);
      break;
    case BlendMode::Dq: {
      const Mat3 r = probe.rotation.toRotationMatrix();
      const DualQuaternion motion = make_dual_quat(probe.rotation, centre + p.displacement - r * centre);
      put_quaternion(record, data, motion.real);
      put_quaternion(record, data + 4, motion.dual);
      break;
    }
    case BlendMode::Linear:
      put_rows(record, data, Mat3(probe.linear - Mat3::Identity()), 3);
      put_vec3(record, data + 9, probe.linear * origin + probe.offset - origin);
      break;
  }
}

}  // namespace

std::size_t frame_buffer_floats(const DeformFrame& frame) {
  std::size_t floats = frame.probes.size() * kProbeFloats;
  for (int component = 0; component < 3; ++component) floats += 2 * ramp(frame.weights, component).curve.size();
  return floats;
}

void write_frame_buffer(const DeformFrame& frame, const Vec3& origin, std::span<float> out) {
  assert(out.size() >= frame_buffer_floats(frame));
  assert(frame.probes.size() == frame.weight_probes.size());
  std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(frame.probes.size() * kProbeFloats), 0.0f);
  for (std::size_t i = 0; i < frame.probes.size(); ++i) {
    write_record(frame.blend, frame.probes[i], frame.weight_probes[i], origin,
                 out.subspan(i * kProbeFloats, kProbeFloats));
  }
  std::size_t at = frame.probes.size() * kProbeFloats;
  for (int component = 0; component < 3; ++component) {
    for (const auto& [u, f] : ramp(frame.weights, component).curve) {
      out[at++] = static_cast<float>(u);
      out[at++] = static_cast<float>(f);
    }
  }
}

DeformPush make_push(const DeformFrame& frame, const Vec3& origin, std::uint32_t points, std::uint32_t vectors,
                     std::uint32_t normals) {
  DeformPush push{};
  push.point_count = points;
  push.probe_count = static_cast<uint>(frame.probes.size());
  push.vector_count = vectors;
  push.normal_count = normals;
  push.envelope = static_cast<float>(frame.weights.envelope);
  auto at = static_cast<uint>(frame.probes.size() * kProbeFloats);
  for (int component = 0; component < 3; ++component) {
    const WeightSettings& settings = ramp(frame.weights, component);
    push.power[component] = static_cast<float>(settings.power);
    push.curve_offset[component] = at;
    push.curve_count[component] = static_cast<uint>(settings.curve.size());
    at += static_cast<uint>(2 * settings.curve.size());
  }
  for (int k = 0; k < 3; ++k) push.origin[k] = static_cast<float>(origin(k));
  push.grid_offset = static_cast<uint>(frame_buffer_floats(frame));  // the grid follows the curves
  return push;
}

SpecialisationKey specialisation_key(const DeformFrame& frame, const PointLayout& points, std::uint32_t workgroup_size,
                                     const PassChoice& passes) {
  const bool probe_grid = passes.probe_grid;
  const bool straight_line = passes.straight_line;
  SpecialisationKey key{};
  key[kSpecBlendMode] = static_cast<uint>(frame.blend);
  key[kSpecFalloffRotation] = static_cast<uint>(frame.weights.rotation.falloff);
  key[kSpecFalloffStretch] = static_cast<uint>(frame.weights.stretch.falloff);
  key[kSpecFalloffTranslation] = static_cast<uint>(frame.weights.translation.falloff);
  key[kSpecNormalisationRotation] = static_cast<uint>(frame.weights.rotation.normalisation);
  key[kSpecNormalisationStretch] = static_cast<uint>(frame.weights.stretch.normalisation);
  key[kSpecNormalisationTranslation] = static_cast<uint>(frame.weights.translation.normalisation);
  key[kSpecComponentsEqual] = frame.weights.components_equal() ? 1u : 0u;
  key[kSpecHasMask] = points.has_mask ? 1u : 0u;
  key[kSpecWorkgroupSize] = workgroup_size;
  // Straight-line probes for small rigs (deform_layout.h: llvmpipe reads buffers inside loops
  // lane by lane); a loop beyond.
  const std::size_t probes = frame.probes.size();
  key[kSpecUnrolledProbes] =
      straight_line && !probe_grid && probes <= kMaxUnrolledProbes ? static_cast<uint>(probes) : 0u;
  key[kSpecProbeGrid] = probe_grid ? 1u : 0u;
  key[kSpecTexelRecords] = (probe_grid || !straight_line) && passes.texel_records ? 1u : 0u;
  const bool uniform = key[kSpecUnrolledProbes] != 0 ? passes.uniform_straight_line : passes.uniform_loop;
  key[kSpecUniformFrame] = uniform && !probe_grid && key[kSpecTexelRecords] == 0 ? 1u : 0u;
  key[kSpecUniformFrameVec4s] = passes.uniform_frame_vec4s;
  for (int component = 0; component < 3; ++component) {
    if (ramp(frame.weights, component).power == 2.0) key[kSpecSquarePowers] |= 1u << component;
  }
  key[kSpecVectorCount] = points.vectors;
  key[kSpecNormalCount] = points.normals;
  return key;
}

}  // namespace probedeform::gpu
