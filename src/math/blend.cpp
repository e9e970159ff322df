#include "math/blend.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <string>

#include "math/lie_compose.hpp"
#include "math/matrix_function.hpp"
#include "math/so3.hpp"
#include "math/sym3.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

constexpr std::array<BlendMode, 8> kModes = {BlendMode::Lie,  BlendMode::LieOrigin, BlendMode::Se3, BlendMode::Log3,
                                             BlendMode::Log4, BlendMode::Quat,      BlendMode::Dq,  BlendMode::Linear};
constexpr std::array<std::string_view, 8> kModeNames = {"lie",  "lie-origin", "se3", "log3",
                                                        "log4", "quat",       "dq",  "linear"};

double sum(std::span<const double> w) {
  double s = 0.0;
  for (double v : w) s += v;
  return s;
}

// The probes a blend runs over, as seen by the formulas below: probes.size() of them,
// probes[j] the one that weights[j] belong to. Dense: every probe of the span, in order.
// Listed: probes[indices[j]], for the sparse blend(). One template of each formula serves
// both, so the two run the same operations in the same order on the probes they visit.
struct Dense {
  std::span<const BlendProbe> all;
  std::size_t size() const { return all.size(); }
  const BlendProbe& operator[](std::size_t j) const { return all[j]; }
};

struct Listed {
  std::span<const BlendProbe> all;
  std::span<const std::uint32_t> indices;
  std::size_t size() const { return indices.size(); }
  const BlendProbe& operator[](std::size_t j) const { return all[indices[j]]; }
};

// c̄ = Σ |w_i| c_i / Σ |w_i|; any value (here 0) when all weights are 0.
template <class Probes>
Vec3 blended_centre(const Probes& probes, std::span<const double> w) {
  Vec3 centre = Vec3::Zero();
  double total = 0.0;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    centre += std::abs(w[i]) * probes[i].parameters.centre;
    total += std::abs(w[i]);
  }
  return total > 0.0 ? Vec3(centre / total) : Vec3::Zero();
}

template <class Probes>
Vec3 blended_displacement(const Probes& probes, std::span<const double> w) {
  Vec3 t = Vec3::Zero();
  for (std::size_t i = 0; i < probes.size(); ++i) t += w[i] * probes[i].parameters.displacement;
  return t;
}

template <class Probes>
Mat3 blended_log_stretch(const Probes& probes, std::span<const double> w) {
  Mat3 y = Mat3::Zero();
  for (std::size_t i = 0; i < probes.size(); ++i) y += w[i] * probes[i].parameters.log_stretch;
  return y;
}

// S̄ = I + Σ w_i (S_i - I): the quat and dq modes' linear blend of stretches.
template <class Probes>
Mat3 blended_stretch(const Probes& probes, std::span<const double> w) {
  Mat3 s = Mat3::Identity();
  for (std::size_t i = 0; i < probes.size(); ++i) {
    s += w[i] * (probes[i].stretch - Mat3::Identity());
  }
  return s;
}

// x -> J (x - c̄) + c̄ + t̄ as linear part and offset.
Affine about_centre(const Mat3& j, const Vec3& centre, const Vec3& displacement) {
  return {j, centre + displacement - j * centre};
}

// x -> G (S (x - c̄) + c̄) for a rigid G: stretch about the centre, then the rigid motion.
Affine rigid_after_stretch(const Affine& rigid, const Mat3& stretch, const Vec3& centre) {
  return {rigid.linear * stretch, rigid.linear * (centre - stretch * centre) + rigid.offset};
}

// The quaternion whose hemisphere the others' signs follow (quat: q_i, dq: the real part of
// each motion): the first probe with nonzero weight, in the order of the probes. With none,
// every term the sign multiplies is ±0 and adds nothing, so any reference gives the same
// result; the identity then stands in (there may be no probe at all).
template <class Probes, class Part>
Quaternion reference_of(const Probes& probes, std::span<const double> w, Part part) {
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i] != 0.0) return part(probes[i]);
  }
  return Quaternion::Identity();
}

// The scalar reference of the deformer's lie kernel (deform/lie_kernel.cpp): the same sums
// in the same order, then the same compose_lie.
template <class Probes>
Affine blend_lie(const Probes& probes, const BlendWeights& w) {
  Vec3 omega = Vec3::Zero();
  for (std::size_t i = 0; i < probes.size(); ++i) omega += w.rotation[i] * probes[i].parameters.omega;
  return detail::compose_lie(omega, to_sym3(blended_log_stretch(probes, w.stretch)),
                             blended_centre(probes, w.translation), blended_displacement(probes, w.translation));
}

template <class Probes>
Affine blend_lie_origin(const Probes& probes, const BlendWeights& w) {
  Vec3 omega = Vec3::Zero();
  Vec3 offset = Vec3::Zero();
  for (std::size_t i = 0; i < probes.size(); ++i) {
    omega += w.rotation[i] * probes[i].parameters.omega;
    offset += w.translation[i] * probes[i].offset;
  }
  return {exp_so3(omega) * exp_sym(blended_log_stretch(probes, w.stretch)), offset};
}

template <class Probes>
Affine blend_se3(const Probes& probes, const BlendWeights& w) {
  Twist xi;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    xi.omega += w.rotation[i] * probes[i].twist.omega;
    xi.u += w.rotation[i] * probes[i].twist.u;
  }
  const Mat4 g = exp_se3(xi);
  return rigid_after_stretch({linear_part(g), translation_part(g)}, exp_sym(blended_log_stretch(probes, w.stretch)),
                             blended_centre(probes, w.translation));
}

template <class Probes>
Affine blend_log3(const Probes& probes, const BlendWeights& w) {
  Mat3 log = Mat3::Zero();
  for (std::size_t i = 0; i < probes.size(); ++i) log += w.rotation[i] * probes[i].log_linear;
  return about_centre(exp_matrix(log), blended_centre(probes, w.translation),
                      blended_displacement(probes, w.translation));
}

template <class Probes>
Affine blend_log4(const Probes& probes, const BlendWeights& w) {
  Mat4 log = Mat4::Zero();
  for (std::size_t i = 0; i < probes.size(); ++i) log += w.rotation[i] * probes[i].log_transform;
  const Mat4 a = exp_matrix(log);
  return {linear_part(a), translation_part(a)};
}

template <class Probes>
Affine blend_quat(const Probes& probes, const BlendWeights& w) {
  const Quaternion reference = reference_of(probes, w.rotation, [](const BlendProbe& p) { return p.rotation; });
  Eigen::Vector4d q = (1.0 - sum(w.rotation)) * Quaternion::Identity().coeffs();
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const double sign = dot(probes[i].rotation, reference) < 0.0 ? -1.0 : 1.0;
    q += sign * w.rotation[i] * probes[i].rotation.coeffs();
  }
  const double norm = q.norm();
  const Mat3 r = norm > 0.0 ? Quaternion(q / norm).toRotationMatrix() : Mat3::Identity();
  return about_centre(r * blended_stretch(probes, w.stretch), blended_centre(probes, w.translation),
                      blended_displacement(probes, w.translation));
}

template <class Probes>
Affine blend_dq(const Probes& probes, const BlendWeights& w) {
  const Quaternion reference = reference_of(probes, w.rotation, [](const BlendProbe& p) { return p.motion.real; });
  // The identity takes the weight the probes leave.
  DualQuaternion sum_dq{Quaternion(0, 0, 0, 0), Quaternion(0, 0, 0, 0)};
  add_scaled(sum_dq, 1.0 - sum(w.rotation), DualQuaternion{});
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const double sign = dot(probes[i].motion.real, reference) < 0.0 ? -1.0 : 1.0;
    add_scaled(sum_dq, sign * w.rotation[i], probes[i].motion);
  }
  return rigid_after_stretch(rigid_motion(sum_dq), blended_stretch(probes, w.stretch),
                             blended_centre(probes, w.translation));
}

template <class Probes>
Affine blend_linear(const Probes& probes, const BlendWeights& w) {
  Affine result;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    result.linear += w.rotation[i] * (probes[i].linear - Mat3::Identity());
    result.offset += w.rotation[i] * probes[i].offset;
  }
  return result;
}

template <class Probes>
Affine blend_probes(BlendMode mode, const Probes& probes, const BlendWeights& weights) {
  assert(weights.rotation.size() == probes.size());
  assert(weights.stretch.size() == probes.size());
  assert(weights.translation.size() == probes.size());
  switch (mode) {
    case BlendMode::Lie:
      return blend_lie(probes, weights);
    case BlendMode::LieOrigin:
      return blend_lie_origin(probes, weights);
    case BlendMode::Se3:
      return blend_se3(probes, weights);
    case BlendMode::Log3:
      return blend_log3(probes, weights);
    case BlendMode::Log4:
      return blend_log4(probes, weights);
    case BlendMode::Quat:
      return blend_quat(probes, weights);
    case BlendMode::Dq:
      return blend_dq(probes, weights);
    case BlendMode::Linear:
      return blend_linear(probes, weights);
  }
  return {};
}

// The value a mode needs of a probe, or an error naming the probe when it has none.
template <class T>
T representable(const std::optional<T>& value, std::string_view probe_name, std::string_view why) {
  if (!value) {
    throw InputError("probe '" + std::string(probe_name) + "': " + std::string(why) + "; use another blend");
  }
  return *value;
}

}  // namespace

std::optional<BlendMode> parse_blend_mode(std::string_view name) {
  for (std::size_t i = 0; i < kModes.size(); ++i) {
    if (kModeNames[i] == name) return kModes[i];
  }
  return std::nullopt;
}

std::string_view blend_mode_name(BlendMode mode) { return kModeNames[static_cast<std::size_t>(mode)]; }

std::span<const BlendMode> all_blend_modes() { return kModes; }

BlendProbe prepare_blend_probe(BlendMode mode, const ProbeParameters& parameters, std::string_view probe_name) {
  BlendProbe p;
  p.parameters = parameters;
  const Mat4 transform = compose(parameters);
  p.linear = linear_part(transform);
  p.offset = translation_part(transform);
  p.stretch = exp_sym(parameters.log_stretch);
  const Mat3 rotation = exp_so3(parameters.omega);
  // The rigid part G: x -> R (x - c) + c + t.
  const Vec3 rigid_translation = parameters.centre + parameters.displacement - rotation * parameters.centre;
  switch (mode) {
    case BlendMode::Se3:
      p.twist = representable(log_se3(parameters.omega, rigid_translation), probe_name,
                              "the se3 blend has no screw motion for a whole number of turns with "
                              "a sideways translation");
      break;
    case BlendMode::Log3:
      p.log_linear = representable(log_matrix(p.linear), probe_name,
                                   "its linear part has no real principal logarithm (a half turn?), "
                                   "which the log3 blend needs");
      break;
    case BlendMode::Log4:
      p.log_transform = representable(log_matrix(transform), probe_name,
                                      "its transform has no real principal logarithm (a half turn?), "
                                      "which the log4 blend needs");
      break;
    default:
      break;
  }
  p.rotation = Quaternion(rotation).normalized();
  if (p.rotation.w() < 0.0) p.rotation.coeffs() *= -1.0;
  p.motion = make_dual_quat(p.rotation, rigid_translation);
  return p;
}

Affine blend(BlendMode mode, std::span<const BlendProbe> probes, const BlendWeights& weights) {
  return blend_probes(mode, Dense{probes}, weights);
}

Affine blend(BlendMode mode, std::span<const BlendProbe> probes, std::span<const std::uint32_t> indices,
             const BlendWeights& weights) {
  assert(std::is_sorted(indices.begin(), indices.end()));
  assert(std::adjacent_find(indices.begin(), indices.end()) == indices.end());
  assert(indices.empty() || indices.back() < probes.size());
  return blend_probes(mode, Listed{probes, indices}, weights);
}

}  // namespace probedeform
