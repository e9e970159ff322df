#pragma once
// The rig file (docs/rig.md): probes, their rest frames and poses or keys, and how
// their influence is weighted and blended.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "math/blend.hpp"
#include "math/types.hpp"
#include "rig/attribute_type.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {

struct AxisAngle {
  Vec3 axis = Vec3::UnitZ();  // unit length after parsing
  double degrees = 0.0;
};

// A pose as written: a matrix (the posed frame itself), or a change of the rest frame
// about the probe's centre: scale along the rest axes, then rotate (world axis), then
// translate (world).
struct PoseSpec {
  std::optional<Mat4> matrix;
  Vec3 scale = Vec3::Ones();
  std::optional<AxisAngle> rotate;
  Vec3 translate = Vec3::Zero();
};

struct Key {
  double frame = 1.0;
  PoseSpec pose;
};

struct ProbeSpec {
  std::string name;  // default "probe<i>"
  double radius = 1.0;
  double strength = 1.0;
  double constraint_radius = 0.5;  // default radius / 2
  Mat4 rest = Mat4::Identity();
  PoseSpec pose;          // used when keys is empty
  std::vector<Key> keys;  // sorted by frame, frames distinct
};

// One entry of the rig's "attributes" object: how the point attribute `name` follows
// the deformation.
struct RigAttribute {
  std::string name;
  AttributeType type = AttributeType::None;

  bool operator==(const RigAttribute&) const = default;
};

struct Rig {
  int version = 1;
  BlendMode blend = BlendMode::Lie;
  WeightConfig weights;
  double fps = 24.0;
  std::vector<ProbeSpec> probes;         // never empty
  std::vector<RigAttribute> attributes;  // in file order, names distinct; empty if none
};

// Parses and validates a rig. `source` names the file in messages. Throws InputError
// "<source>: <key path>: <what is wrong>" for malformed JSON ("<source>: invalid JSON at
// byte N: ..."), unknown or doubled keys, missing required keys, wrong types, numbers that
// overflow to Inf, out-of-range values, a mirrored, singular or non-finite frame
// (FrameDefect), a probe transform out of range or ill-conditioned (TransformDefect),
// duplicate probe names or key frames, an empty probe list, an unknown attribute type.
// Keys that begin with '_' are ignored, with their values, at any level.
//
// The ranges keep every backend's results finite (the float ones overflow at 3.4e38) for
// cache points within 1e15 of the origin: positions and translations (rest position, a
// matrix's translation, translate) within 1e15 in each coordinate; radius and
// constraint_radius, scale factors and the stretches of each probe transform in
// [1e-15, 1e15]; strength in [0, 1e15]; a curve's f within 1e15; key frames within 1e15;
// fps in (0, 1e6]; |degrees| <= 1e9; envelope in [0, 1]. Then, with weights that sum to
// at most 1 (normalise linear, cap or softmax), a deformed point is below 1e31 and a
// squared distance to a centre below 1e32. Unnormalised weights ("none") can exceed any
// bound near a centre; what they overflow is found when deforming.
//
// Keys come back sorted by frame. load_rig throws IoError when the file cannot be read.
Rig parse_rig(std::string_view json_text, std::string_view source);
Rig load_rig(const std::filesystem::path& path);
// The rig file's text as read (what load_rig parses); throws IoError as load_rig does.
std::string read_rig_text(const std::filesystem::path& path);

// One probe at one frame: its frames, and the rotation vector whose branch its ω takes
// (absent: principal).
struct ProbeAtFrame {
  std::string name;
  double radius = 1.0;
  double strength = 1.0;
  double constraint_radius = 0.5;
  ProbeParameters parameters;  // ψ(A) on the rig's branch
};

// Evaluates every probe at `frame` (fractional allowed; InputError if not finite). Branches
// come from the rig alone: keys are walked in time order, each taking its stated axis·angle
// or, without one, the branch nearest the previous key's ω; between keys the two key
// transforms are blended with the rig's own blend (weights 1-u, u) and ω is the same blend
// of the keys' ω. Before the first key and after the last, the end key holds. Between keys, throws InputError naming
// the probe when the blend cannot represent a key (prepare_blend_probe) or gives a
// transform that is no probe's (the linear blend of 0 and 180 degrees is flat halfway).
std::vector<ProbeAtFrame> evaluate_rig(const Rig& rig, double frame);

// The posed frame a PoseSpec describes for a probe with rest frame `rest`, and the
// rotation vector stated by it (axis · radians), if any.
Mat4 pose_frame(const Mat4& rest, const PoseSpec& pose);
std::optional<Vec3> stated_rotation(const PoseSpec& pose);

// Why a 4x4 matrix cannot be a probe frame (math.md "Conventions": det L(M) > 0), checked
// for every rest frame, pose and key when a rig is parsed.
enum class FrameDefect {
  NotFinite,  // an entry, det L or the product of L's column norms is not finite
  Singular,   // det L = 0, or |det L| < 1e-12 · |L e0| |L e1| |L e2| (axes nearly dependent)
  Mirrored,   // det L < 0
};
std::optional<FrameDefect> frame_defect(const Mat4& frame);
// "mirrored frame (det < 0)", "singular frame", "frame not finite".
std::string_view frame_defect_message(FrameDefect defect);

// Why a probe's transform A = M M0^-1 cannot be parametrised to useful accuracy: checked
// for every pose and key when a rig is parsed, and for the blend between keys.
enum class TransformDefect {
  OutOfRange,      // not finite, or a singular value of Â beyond 1e15 or below 1e-15
  IllConditioned,  // Â's largest singular value over its smallest exceeds 1e12
};
std::optional<TransformDefect> transform_defect(const Mat4& rest, const Mat4& pose);
std::string_view transform_defect_message(TransformDefect defect);

// Each key's parameters on the branch of the key walk (evaluate_rig): index k for
// probe.keys[k]. Empty when the probe has no keys.
std::vector<ProbeParameters> key_parameters(const ProbeSpec& probe);

}  // namespace probedeform
