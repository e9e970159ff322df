// A rig at one frame: each probe's parameters ψ(A) on the branch the rig itself fixes
// (math.md "Parameters": the branch comes from the rig alone, walking its keys in time
// order), so any frame can be evaluated on its own with the same result.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <string>

#include "math/probe.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"
#include "util/parallel_indices.hpp"

namespace probedeform {
namespace {

// The first `count` keys' parameters. Each key's ω is the log of its R nearest to its
// stated axis·angle, or without one nearest to the previous key's ω (the paper's rotation
// consistency); the first key without a stated rotation takes the principal log.
std::vector<ProbeParameters> walk_keys(const ProbeSpec& probe, std::size_t count) {
  std::vector<ProbeParameters> parameters;
  parameters.reserve(count);
  std::optional<Vec3> previous;
  for (std::size_t k = 0; k < count; ++k) {
    const PoseSpec& pose = probe.keys[k].pose;
    const std::optional<Vec3> stated = stated_rotation(pose);
    parameters.push_back(parametrise(probe.rest, pose_frame(probe.rest, pose), stated ? stated : previous));
    previous = parameters.back().omega;
  }
  return parameters;
}

// The shortest text that reads back as the frame ("2", "2.5").
std::string format_frame(double frame) {
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), frame);
  return std::string(text.data(), result.ptr);
}

// u in [0, 1] of `frame` between two distinct key frames; the halved form keeps the
// differences finite when the frames are near the ends of the double range.
double key_fraction(double frame, double from, double to) {
  double u = (frame - from) / (to - from);
  if (!std::isfinite(u)) u = (frame / 2 - from / 2) / (to / 2 - from / 2);
  return std::clamp(u, 0.0, 1.0);
}

ProbeParameters keyed_parameters(const Rig& rig, const ProbeSpec& probe, double frame) {
  const std::vector<Key>& keys = probe.keys;
  // Before the first key and after the last, the end key holds (rig.md "keys").
  if (frame <= keys.front().frame) return walk_keys(probe, 1).front();
  if (frame >= keys.back().frame) return walk_keys(probe, keys.size()).back();
  // keys[next - 1].frame <= frame < keys[next].frame.
  const auto after =
      std::upper_bound(keys.begin(), keys.end(), frame, [](double f, const Key& key) { return f < key.frame; });
  const auto next = static_cast<std::size_t>(after - keys.begin());
  const std::vector<ProbeParameters> walked = walk_keys(probe, next + 1);
  const ProbeParameters& from = walked[next - 1];
  const ProbeParameters& to = walked[next];
  if (frame == keys[next - 1].frame) return from;  // exactly on a key: no blend rounding

  // The rig's own blend of the two keys, as if they were two probes with weights 1-u, u
  // at every point; both share the rest frame, so the centre is the probe's own.
  const double u = key_fraction(frame, keys[next - 1].frame, keys[next].frame);
  const std::array<BlendProbe, 2> ends = {prepare_blend_probe(rig.blend, from, probe.name),
                                          prepare_blend_probe(rig.blend, to, probe.name)};
  const std::array<double, 2> w = {1.0 - u, u};
  const Affine transform = blend(rig.blend, ends, BlendWeights{w, w, w});
  const Mat4 posed = transform.matrix() * probe.rest;
  // Only the linear blend can pass through a singular or mirrored transform (0 and 180
  // degrees average to a flat one); every other mode's linear part is an exponential or a
  // rotation times a positive definite stretch. Either way the in-between pose must be
  // one that parametrise can take, as the parser made sure for the keys themselves.
  std::optional<std::string> defect;
  if (const auto frame_problem = frame_defect(posed)) {
    defect = frame_defect_message(*frame_problem);
  } else if (const auto transform_problem = transform_defect(probe.rest, posed)) {
    defect = transform_defect_message(*transform_problem);
  }
  if (defect) {
    throw InputError("probe '" + probe.name + "': between its keys at frames " + format_frame(keys[next - 1].frame) +
                     " and " + format_frame(keys[next].frame) + ", the " + std::string(blend_mode_name(rig.blend)) +
                     " blend cannot pose it at frame " + format_frame(frame) + " (" + *defect + "); use another blend");
  }
  // ω takes the branch nearest the same blend of the keys' ω, so 0 and 720 degrees pass
  // through 360 halfway rather than through the principal log of R(360) = I.
  const Vec3 omega_near = (1.0 - u) * from.omega + u * to.omega;
  return parametrise(probe.rest, posed, omega_near);
}

}  // namespace

std::vector<ProbeParameters> key_parameters(const ProbeSpec& probe) { return walk_keys(probe, probe.keys.size()); }

std::vector<ProbeAtFrame> evaluate_rig(const Rig& rig, double frame) {
  if (!std::isfinite(frame)) {
    throw InputError("frame " + std::to_string(frame) + ": expected a finite number");
  }
  // Probe by probe on every core: a few microseconds each (a polar decomposition and a log,
  // more for keys), 30 ms a frame at 10,000 probes on one core.
  std::vector<ProbeAtFrame> probes(rig.probes.size());
  parallel_indices(rig.probes.size(), [&](std::size_t i) {
    const ProbeSpec& spec = rig.probes[i];
    ProbeAtFrame& probe = probes[i];
    probe.name = spec.name;
    probe.radius = spec.radius;
    probe.strength = spec.strength;
    probe.constraint_radius = spec.constraint_radius;
    probe.parameters = spec.keys.empty()
                           ? parametrise(spec.rest, pose_frame(spec.rest, spec.pose), stated_rotation(spec.pose))
                           : keyed_parameters(rig, spec, frame);
  });
  return probes;
}

}  // namespace probedeform
