// Reading a rig file (docs/rig.md): JSON in, a validated Rig out. Every key of the
// spec is read and nothing else; every error names the source and the key path, e.g.
// "rig.json: probes[2].pose.rotate.degrees: expected a number".
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <exception>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <optional>
#include <string>
#include <system_error>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "rig/rig.hpp"
#include "rig/rig_json.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

using detail::JsonValue;

// The shortest text that reads back as `value` ("5", "0.1", "1e+300").
std::string format_number(double value) {
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  return std::string(text.data(), result.ptr);
}

// The ranges of rig.hpp, which keep every backend's results finite: positions and
// translations, lengths and stretches within 1e15 (and 1e-15) leave a deformed point below
// 1e31, its squared distances below 1e32, well inside float's 3.4e38.
struct Range {
  double low;
  double high;
  std::string_view text;  // as messages print it
  bool open_low = false;  // low itself excluded
};
constexpr Range kCoordinates{-1e15, 1e15, "[-1e15, 1e15]"};
constexpr Range kLengths{1e-15, 1e15, "[1e-15, 1e15]"};  // radii
constexpr Range kScales{1e-15, 1e15, "[1e-15, 1e15]"};   // scale factors
constexpr Range kStrengths{0.0, 1e15, "[0, 1e15]"};
constexpr Range kCurveValues{-1e15, 1e15, "[-1e15, 1e15]"};  // f of a curve
constexpr Range kFrames{-1e15, 1e15, "[-1e15, 1e15]"};       // key frames: exact in a double
constexpr Range kEnvelope{0.0, 1.0, "[0, 1]"};
// A million frames a second, past any camera: velocities (displacement times fps) stay
// finite in float.
constexpr Range kFps{0.0, 1e6, "(0, 1e6]", true};

// A JSON value together with where it is, so that every message can name its key path
// ("probes[1].pose"). The path is built only when a message needs it: a field knows its
// parent field (which outlives it: fields are made for the values below them, while
// their parent is being read) and its key or index. The root has the empty path.
class Field {
 public:
  Field(JsonValue value, std::string_view source) : value_(value), source_(source) {}
  Field(JsonValue value, const Field& parent, std::string_view key)
      : value_(value), parent_(&parent), key_(key), source_(parent.source_) {}
  Field(JsonValue value, const Field& parent, std::size_t index)
      : value_(value), parent_(&parent), index_(index), is_element_(true), source_(parent.source_) {}

  const JsonValue& json() const { return value_; }
  std::string_view source() const { return source_; }

  std::string path() const {
    if (parent_ == nullptr) return {};
    std::string path = parent_->path();
    if (is_element_) return path + "[" + std::to_string(index_) + "]";
    if (!path.empty()) path += ".";
    path += key_;
    return path;
  }

  [[noreturn]] void fail(std::string_view what) const {
    std::string message(source_);
    message += ": ";
    if (const std::string at = path(); !at.empty()) message += at + ": ";
    message += what;
    throw InputError(message);
  }

  Field member(std::string_view key, JsonValue value) const { return Field(value, *this, key); }
  Field element(std::size_t index) const { return Field(value_[index], *this, index); }

  // Any JSON number that is finite as a double. JSON has no NaN or Inf, but a literal such
  // as 1e400 overflows to Inf when read.
  double number() const {
    if (!value_.is_number()) fail("expected a number");
    const double value = value_.number();
    if (!std::isfinite(value)) fail("expected a finite number");
    return value;
  }
  double positive_number() const {
    const double value = number();
    if (!(value > 0.0)) fail("expected a number > 0, got " + format_number(value));
    return value;
  }
  double number_in(const Range& range) const {
    const double value = number();
    const bool above_low = range.open_low ? value > range.low : value >= range.low;
    if (!(above_low && value <= range.high)) {
      fail("expected a number in " + std::string(range.text) + ", got " + format_number(value));
    }
    return value;
  }
  std::string string() const {
    if (!value_.is_string()) fail("expected a string");
    std::string value(value_.string());
    if (value.empty()) fail("expected a non-empty string");
    return value;
  }
  // An array of exactly `size` elements.
  void expect_array(std::size_t size, std::string_view of) const {
    if (!value_.is_array() || value_.size() != size) {
      fail("expected an array of " + std::to_string(size) + " " + std::string(of));
    }
  }
  // The elements are read in order, so that a message names the first bad one.
  Vec3 vec3() const {
    expect_array(3, "numbers");
    Vec3 v;
    for (Eigen::Index i = 0; i < 3; ++i) v[i] = element(static_cast<std::size_t>(i)).number();
    return v;
  }
  Vec3 vec3(const Range& range) const {
    expect_array(3, "numbers");
    Vec3 v;
    for (Eigen::Index i = 0; i < 3; ++i) {
      v[i] = element(static_cast<std::size_t>(i)).number_in(range);
    }
    return v;
  }
  // 16 numbers, row-major, last row 0 0 0 1 (an affine frame), the translation (elements
  // 3, 7 and 11) within kCoordinates.
  Mat4 matrix() const {
    expect_array(16, "numbers (a row-major 4x4 matrix)");
    Mat4 m;
    for (Eigen::Index row = 0; row < 4; ++row) {
      for (Eigen::Index col = 0; col < 4; ++col) {
        const Field entry = element(static_cast<std::size_t>(4 * row + col));
        m(row, col) = row < 3 && col == 3 ? entry.number_in(kCoordinates) : entry.number();
      }
    }
    if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) fail("last row must be 0 0 0 1");
    return m;
  }

 private:
  JsonValue value_;
  const Field* parent_ = nullptr;
  std::string_view key_;
  std::size_t index_ = 0;
  bool is_element_ = false;
  std::string_view source_;
};

// A JSON object whose keys are checked against the known ones when it is opened: a typo
// must not pass silently (rig.md). Keys that begin with '_' never reach it (JsonReader).
class Object {
 public:
  Object(const Field& field, std::initializer_list<std::string_view> known) : field_(field) {
    if (!field.json().is_object()) field.fail("expected an object");
    const JsonValue& object = field.json();
    for (std::size_t i = 0; i < object.size(); ++i) {
      if (std::find(known.begin(), known.end(), object.key(i)) == known.end()) {
        field_.member(object.key(i), object[i]).fail("unknown key");
      }
    }
  }

  const Field& field() const { return field_; }
  bool has(std::string_view key) const { return field_.json().find(key).has_value(); }
  std::optional<Field> find(std::string_view key) const {
    const auto value = field_.json().find(key);
    if (!value) return std::nullopt;
    return field_.member(key, *value);
  }
  Field require(std::string_view key) const {
    if (auto found = find(key)) return *found;
    field_.member(key, field_.json()).fail("missing");
  }

 private:
  Field field_;
};

// A named choice: the value, or an error listing the spellings.
template <typename Enum, typename Parse>
Enum choice(const Field& field, Parse parse, std::string_view what, std::string_view choices) {
  if (!field.json().is_string()) field.fail("expected a string");
  const std::string name(field.json().string());
  if (const std::optional<Enum> value = parse(name)) return *value;
  field.fail("unknown " + std::string(what) + " \"" + name + "\" (expected " + std::string(choices) + ")");
}

BlendMode read_blend_mode(const Field& field) {
  std::string choices;
  const auto modes = all_blend_modes();
  for (std::size_t i = 0; i < modes.size(); ++i) {
    if (i > 0) choices += (i + 1 == modes.size()) ? " or " : ", ";
    choices += blend_mode_name(modes[i]);
  }
  return choice<BlendMode>(field, parse_blend_mode, "blend mode", choices);
}

// f(d / r) as points (u, f), u strictly increasing, at least two of them.
std::vector<std::pair<double, double>> read_curve(const Field& field) {
  if (!field.json().is_array() || field.json().size() < 2) {
    field.fail("expected an array of at least 2 [u, f] points");
  }
  std::vector<std::pair<double, double>> curve;
  for (std::size_t i = 0; i < field.json().size(); ++i) {
    const Field point = field.element(i);
    point.expect_array(2, "numbers [u, f]");
    const double u = point.element(0).number();
    const double f = point.element(1).number_in(kCurveValues);
    if (!curve.empty() && !(u > curve.back().first)) {
      point.element(0).fail("u must increase strictly (previous point has u = " + format_number(curve.back().first) +
                            ")");
    }
    curve.emplace_back(u, f);
  }
  return curve;
}

// mode, power, normalise, curve: the keys that both `weights` and its per-component
// overrides have. Keys absent from `object` leave `settings` as they were, which is how an
// override inherits the common values.
void read_weight_settings(const Object& object, WeightSettings& settings) {
  if (auto mode = object.find("mode")) {
    settings.falloff = choice<Falloff>(*mode, parse_falloff, "mode", "inverse, cutoff, curve or harmonic");
  }
  if (auto power = object.find("power")) settings.power = power->positive_number();
  if (auto normalise = object.find("normalise")) {
    settings.normalisation =
        choice<Normalisation>(*normalise, parse_normalisation, "normalise", "linear, cap, none or softmax");
  }
  if (auto curve = object.find("curve")) settings.curve = read_curve(*curve);
}

WeightConfig read_weights(const Field& field) {
  const Object object(field, {"mode", "power", "normalise", "curve", "mask", "rotation", "stretch", "translation"});
  WeightSettings common;
  read_weight_settings(object, common);
  WeightConfig config;
  const std::array<std::pair<std::string_view, WeightSettings*>, 3> components = {{
      {"rotation", &config.rotation},
      {"stretch", &config.stretch},
      {"translation", &config.translation},
  }};
  for (const auto& [key, settings] : components) {
    *settings = common;
    if (auto override_field = object.find(key)) {
      read_weight_settings(Object(*override_field, {"mode", "power", "normalise", "curve"}), *settings);
    }
  }
  if (auto mask = object.find("mask")) config.mask = mask->string();
  return config;
}

// Every probe frame has det L > 0 and is far from singular (math.md "Conventions").
void check_frame(const Field& field, const Mat4& frame) {
  if (const auto defect = frame_defect(frame)) field.fail(frame_defect_message(*defect));
}

Mat4 read_rest(const Field& field) {
  const Object object(field, {"matrix", "position", "axes"});
  if (auto matrix = object.find("matrix")) {
    if (object.has("position") || object.has("axes")) {
      field.fail("matrix excludes position and axes");
    }
    const Mat4 rest = matrix->matrix();
    check_frame(*matrix, rest);
    return rest;
  }
  const auto position = object.find("position");
  if (!position) field.fail("expected matrix, or position with optional axes");
  Mat3 axes = Mat3::Identity();
  if (auto axes_field = object.find("axes")) {
    axes_field->expect_array(3, "axis vectors");
    for (Eigen::Index i = 0; i < 3; ++i) {
      axes.col(i) = axes_field->element(static_cast<std::size_t>(i)).vec3();
    }
    const Mat4 rest = make_affine(axes, position->vec3(kCoordinates));
    check_frame(*axes_field, rest);
    return rest;
  }
  return make_affine(axes, position->vec3(kCoordinates));
}

// The largest stated angle: 1e9 degrees (about 2.8 million turns) still has sub-micro-
// degree resolution in a double, and sin and cos of it in radians are accurate to 1e-8.
// Beyond it the "branch" an angle states is below the rounding of the angle itself.
constexpr double max_degrees = 1e9;

// A unit axis: scaled by its largest entry before normalising, so that an axis as short
// as 1e-300 is still a direction rather than 0/0.
Vec3 read_axis(const Field& field) {
  const Vec3 axis = field.vec3();
  const double largest = axis.cwiseAbs().maxCoeff();
  if (largest == 0.0) field.fail("expected a nonzero axis");
  return (axis / largest).normalized();
}

PoseSpec read_pose(const Field& field, const Mat4& rest) {
  const Object object(field, {"matrix", "scale", "rotate", "translate"});
  PoseSpec pose;
  if (auto matrix = object.find("matrix")) {
    if (object.has("scale") || object.has("rotate") || object.has("translate")) {
      field.fail("matrix excludes scale, rotate and translate");
    }
    pose.matrix = matrix->matrix();
    check_frame(*matrix, *pose.matrix);
    return pose;
  }
  if (auto scale = object.find("scale")) pose.scale = scale->vec3(kScales);
  if (auto rotate = object.find("rotate")) {
    const Object rotate_object(*rotate, {"axis", "degrees"});
    const Field degrees = rotate_object.require("degrees");
    pose.rotate = AxisAngle{read_axis(rotate_object.require("axis")), degrees.number()};
    if (!(std::abs(pose.rotate->degrees) <= max_degrees)) {
      degrees.fail("expected at most 1e9 degrees either way, got " + format_number(pose.rotate->degrees));
    }
  }
  if (auto translate = object.find("translate")) pose.translate = translate->vec3(kCoordinates);
  // Scale is the only part that can spoil a valid rest frame (rotation and translation
  // keep det and finiteness), so it takes the blame; without it, the pose itself.
  check_frame(object.find("scale").value_or(field), pose_frame(rest, pose));
  return pose;
}

// A = M M0^-1 must be usable too: two valid frames of wildly different sizes or shapes can
// still overflow it or make it too ill-conditioned to parametrise.
void check_transform(const Field& field, const Mat4& rest, const PoseSpec& pose) {
  if (const auto defect = transform_defect(rest, pose_frame(rest, pose))) {
    field.fail(transform_defect_message(*defect));
  }
}

std::vector<Key> read_keys(const Field& field, const Mat4& rest) {
  if (!field.json().is_array() || field.json().size() == 0) {
    field.fail("expected a non-empty array of keys");
  }
  std::vector<std::pair<Key, std::size_t>> keys;  // each key with its index in the file
  for (std::size_t i = 0; i < field.json().size(); ++i) {
    const Field key_field = field.element(i);
    const Object object(key_field, {"frame", "pose"});
    Key key;
    key.frame = object.require("frame").number_in(kFrames);
    const Field pose_field = object.require("pose");
    key.pose = read_pose(pose_field, rest);
    check_transform(pose_field, rest, key.pose);
    keys.emplace_back(std::move(key), i);
  }
  std::stable_sort(keys.begin(), keys.end(),
                   [](const auto& a, const auto& b) { return a.first.frame < b.first.frame; });
  std::vector<Key> sorted;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0 && keys[i].first.frame == keys[i - 1].first.frame) {
      const auto [first, second] = std::minmax(keys[i - 1].second, keys[i].second);
      field.element(second)
          .member("frame", *field.json()[second].find("frame"))
          .fail("duplicate frame " + format_number(keys[i].first.frame) + " (also keys[" + std::to_string(first) +
                "])");
    }
    sorted.push_back(std::move(keys[i].first));
  }
  return sorted;
}

ProbeSpec read_probe(const Field& field, std::size_t index) {
  const Object object(field, {"name", "radius", "strength", "constraint_radius", "rest", "pose", "keys"});
  ProbeSpec probe;
  probe.name = "probe" + std::to_string(index);
  if (auto name = object.find("name")) probe.name = name->string();
  if (auto radius = object.find("radius")) probe.radius = radius->number_in(kLengths);
  if (auto strength = object.find("strength")) probe.strength = strength->number_in(kStrengths);
  probe.constraint_radius = probe.radius / 2.0;
  if (auto constraint = object.find("constraint_radius")) {
    probe.constraint_radius = constraint->number_in(kLengths);
  }
  if (auto rest = object.find("rest")) probe.rest = read_rest(*rest);
  const auto pose = object.find("pose");
  const auto keys = object.find("keys");
  if (pose && keys) keys->fail("exclusive with pose");
  if (pose) {
    probe.pose = read_pose(*pose, probe.rest);
    check_transform(*pose, probe.rest, probe.pose);
  }
  if (keys) probe.keys = read_keys(*keys, probe.rest);
  return probe;
}

// The probes, read as read_json sends them. The first error stops the reading of probes
// and is kept until the rest of the rig has been checked, so that errors come in the
// order of a rig read whole: the version, the top-level keys and values, then the probes
// in file order.
class ProbeReader final : public detail::JsonElementSink {
 public:
  explicit ProbeReader(std::string_view source)
      : root_(placeholder_.root(), source), probes_field_(placeholder_.root(), root_, "probes") {}
  ProbeReader(const ProbeReader&) = delete;  // its fields point into itself
  ProbeReader& operator=(const ProbeReader&) = delete;

  bool take(JsonValue probe, std::size_t index) override {
    try {
      probes_.push_back(read_probe(Field(probe, probes_field_, index), index));
      return true;
    } catch (const InputError&) {
      error_ = std::current_exception();
      error_index_ = index;
      return false;
    }
  }

  // The probes of `field` (the top-level "probes", whose `count` elements were sent here).
  std::vector<ProbeSpec> take_probes(const Field& field, std::size_t count) {
    if (!field.json().is_array()) field.fail("expected an array of probes");
    check_names();
    if (error_) std::rethrow_exception(error_);
    if (count == 0) field.fail("expected at least one probe");
    return std::move(probes_);
  }

 private:
  // Names identify probes in messages and on the command line, so they must be unique,
  // including the defaults "probe<i>" against names given explicitly. The first probe in
  // file order whose name came before is reported, unless an error came before it. The
  // names are sorted by hash (then name, then position), which touches the probes in
  // order: a hash table of a million names cost more in cache misses than all the rest
  // of the parse.
  void check_names() const {
    struct Named {
      std::size_t hash;
      std::size_t index;
    };
    std::vector<Named> named(probes_.size());
    for (std::size_t i = 0; i < probes_.size(); ++i) {
      named[i] = {std::hash<std::string_view>{}(probes_[i].name), i};
    }
    const auto name = [&](const Named& n) -> const std::string& { return probes_[n.index].name; };
    std::sort(named.begin(), named.end(), [&](const Named& a, const Named& b) {
      if (a.hash != b.hash) return a.hash < b.hash;
      if (const int order = name(a).compare(name(b)); order != 0) return order < 0;
      return a.index < b.index;
    });
    // Each name's second probe, the earliest of them.
    std::size_t repeat = error_ ? error_index_ : probes_.size();
    std::size_t first = 0;
    for (std::size_t i = 1; i < named.size(); ++i) {
      const bool same = named[i].hash == named[i - 1].hash && name(named[i]) == name(named[i - 1]);
      const bool second =
          same && (i == 1 || named[i - 2].hash != named[i].hash || name(named[i - 2]) != name(named[i]));
      if (second && named[i].index < repeat) {
        repeat = named[i].index;
        first = named[i - 1].index;
      }
    }
    if (repeat == (error_ ? error_index_ : probes_.size())) return;
    const Field field(placeholder_.root(), probes_field_, repeat);
    field.member("name", placeholder_.root())
        .fail("duplicate name \"" + probes_[repeat].name + "\" (also probes[" + std::to_string(first) + "])");
  }

  // The tree the probes came from is not kept; only the paths "probes[i]" are needed.
  const detail::JsonTree placeholder_;
  const Field root_;
  const Field probes_field_;
  std::vector<ProbeSpec> probes_;
  std::exception_ptr error_;
  std::size_t error_index_ = 0;
};

// {"NAME": "TYPE"}, in file order.
std::vector<RigAttribute> read_attributes(const Field& field) {
  if (!field.json().is_object()) field.fail("expected an object of \"NAME\": \"TYPE\"");
  std::vector<RigAttribute> attributes;
  const JsonValue& object = field.json();
  for (std::size_t i = 0; i < object.size(); ++i) {
    const std::string name(object.key(i));
    const Field type = field.member(object.key(i), object[i]);
    if (name.empty()) type.fail("expected a non-empty attribute name");
    attributes.push_back(
        {name, choice<AttributeType>(type, parse_attribute_type, "attribute type", attribute_type_choices())});
  }
  return attributes;
}

}  // namespace

Rig parse_rig(std::string_view json_text, std::string_view source) {
  ProbeReader probes(source);
  detail::JsonTree tree;
  const std::size_t probe_count = detail::read_json(json_text, source, "probes", probes, tree);
  const JsonValue json = tree.root();
  const Field root(json, source);
  if (!json.is_object()) root.fail("expected a JSON object at the top level");
  Rig rig;
  // The version is read before the keys are checked, so that a newer file is reported as
  // a newer version rather than as a list of unknown keys.
  if (const auto version = json.find("version")) {
    const double value = root.member("version", *version).number();
    if (value != 1.0) {
      root.member("version", *version).fail("unsupported version " + format_number(value) + " (expected 1)");
    }
  }
  const Object object(root, {"version", "blend", "weights", "envelope", "fps", "attributes", "probes"});
  if (auto blend = object.find("blend")) rig.blend = read_blend_mode(*blend);
  if (auto weights = object.find("weights")) rig.weights = read_weights(*weights);
  if (auto envelope = object.find("envelope")) rig.weights.envelope = envelope->number_in(kEnvelope);
  if (auto fps = object.find("fps")) rig.fps = fps->number_in(kFps);
  if (auto attributes = object.find("attributes")) rig.attributes = read_attributes(*attributes);
  rig.probes = probes.take_probes(object.require("probes"), probe_count);
  return rig;
}

std::string read_rig_text(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw IoError(source + ": cannot read: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(source + ": cannot read: " + std::generic_category().message(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(source + ": cannot read");
  return text;
}

Rig load_rig(const std::filesystem::path& path) { return parse_rig(read_rig_text(path), path.string()); }

}  // namespace probedeform
