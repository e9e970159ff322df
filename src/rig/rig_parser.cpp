// Reading a rig file (shared/spec/rig.md): JSON in, a validated Rig out. Every key of the
// spec is read and nothing else; every error names the source and the key path, e.g.
// "rig.json: probes[2].pose.rotate.degrees: expected a number".
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <system_error>
#include <utility>

#include <nlohmann/json.hpp>

#include "rig/rig.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

using Json = nlohmann::json;

// The shortest text that reads back as `value` ("5", "0.1", "1e+300").
std::string format_number(double value) {
  std::array<char, 32> text{};
  const auto result = std::to_chars(text.data(), text.data() + text.size(), value);
  return std::string(text.data(), result.ptr);
}

// A JSON value together with its key path ("probes[1].pose"), so that every message can
// name where it is. The root has the empty path.
class Field {
 public:
  Field(const Json& value, std::string path, std::string_view source)
      : value_(&value), path_(std::move(path)), source_(source) {}

  const Json& json() const { return *value_; }
  const std::string& path() const { return path_; }
  std::string_view source() const { return source_; }

  [[noreturn]] void fail(std::string_view what) const {
    std::string message(source_);
    message += ": ";
    if (!path_.empty()) message += path_ + ": ";
    message += what;
    throw InputError(message);
  }

  Field member(std::string_view key, const Json& value) const {
    return Field(value, path_.empty() ? std::string(key) : path_ + "." + std::string(key),
                 source_);
  }
  Field element(std::size_t index) const {
    return Field((*value_)[index], path_ + "[" + std::to_string(index) + "]", source_);
  }
  // The path a key of this object would have, for keys that are absent or unknown.
  std::string member_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  // Any JSON number that is finite as a double. JSON has no NaN or Inf, but a literal such
  // as 1e400 overflows to Inf when read.
  double number() const {
    if (!value_->is_number()) fail("expected a number");
    const double value = value_->get<double>();
    if (!std::isfinite(value)) fail("expected a finite number");
    return value;
  }
  double positive_number() const {
    const double value = number();
    if (!(value > 0.0)) fail("expected a number > 0, got " + format_number(value));
    return value;
  }
  std::string string() const {
    if (!value_->is_string()) fail("expected a string");
    std::string value = value_->get<std::string>();
    if (value.empty()) fail("expected a non-empty string");
    return value;
  }
  // An array of exactly `size` elements.
  void expect_array(std::size_t size, std::string_view of) const {
    if (!value_->is_array() || value_->size() != size) {
      fail("expected an array of " + std::to_string(size) + " " + std::string(of));
    }
  }
  Vec3 vec3() const {
    expect_array(3, "numbers");
    return Vec3(element(0).number(), element(1).number(), element(2).number());
  }
  // 16 numbers, row-major, last row 0 0 0 1 (an affine frame).
  Mat4 matrix() const {
    expect_array(16, "numbers (a row-major 4x4 matrix)");
    Mat4 m;
    for (Eigen::Index row = 0; row < 4; ++row) {
      for (Eigen::Index col = 0; col < 4; ++col) {
        m(row, col) = element(static_cast<std::size_t>(4 * row + col)).number();
      }
    }
    if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) fail("last row must be 0 0 0 1");
    return m;
  }

 private:
  const Json* value_;
  std::string path_;
  std::string_view source_;
};

// A JSON object whose keys are checked against the known ones when it is opened: a typo
// must not pass silently (rig.md).
class Object {
 public:
  Object(const Field& field, std::initializer_list<std::string_view> known) : field_(field) {
    if (!field.json().is_object()) field.fail("expected an object");
    for (const auto& [key, value] : field.json().items()) {
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        Field(value, field.member_path(key), field.source()).fail("unknown key");
      }
    }
  }

  const Field& field() const { return field_; }
  bool has(std::string_view key) const { return field_.json().contains(key); }
  std::optional<Field> find(std::string_view key) const {
    const auto it = field_.json().find(key);
    if (it == field_.json().end()) return std::nullopt;
    return field_.member(key, *it);
  }
  Field require(std::string_view key) const {
    if (auto found = find(key)) return *found;
    Field(field_.json(), field_.member_path(key), field_.source()).fail("missing");
  }

 private:
  Field field_;
};

// nlohmann keeps the last of two equal keys in an object; a rig with "radius" twice is as
// likely a mistake as a typo, so the parse callback reports it. Only a stack of the open
// containers is kept; the path is built when a duplicate is found, so deep nesting costs
// memory linear in the depth.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(std::string_view source) : source_(source) {}

  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start: open_.push_back(Level{false, 0, {}, {}}); break;
      case Json::parse_event_t::array_start: open_.push_back(Level{true, 0, {}, {}}); break;
      case Json::parse_event_t::key: {
        Level& level = open_.back();
        level.key = parsed.get<std::string>();
        if (!level.keys.insert(level.key).second) {
          throw InputError(std::string(source_) + ": " + path() + ": duplicate key");
        }
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        open_.pop_back();
        element_done();
        break;
      case Json::parse_event_t::value: element_done(); break;
    }
    return true;
  }

  // The key path of the value being read, e.g. "probes[0].pose.translate[1]".
  std::string path() const {
    std::string result;
    for (const Level& level : open_) {
      if (level.is_array) {
        result += "[" + std::to_string(level.index) + "]";
      } else {
        if (!result.empty()) result += ".";
        result += level.key;
      }
    }
    return result;
  }

 private:
  struct Level {
    bool is_array;
    std::size_t index;  // arrays: the element being read
    std::string key;    // objects: the member being read
    std::set<std::string> keys;
  };

  void element_done() {
    if (!open_.empty() && open_.back().is_array) ++open_.back().index;
  }

  std::string_view source_;
  std::vector<Level> open_;
};

Json parse_json(std::string_view text, std::string_view source) {
  DuplicateKeyCheck duplicates(source);
  try {
    return Json::parse(text.begin(), text.end(),
                       [&duplicates](int depth, Json::parse_event_t event, Json& parsed) {
                         return duplicates(depth, event, parsed);
                       });
  } catch (const Json::parse_error& error) {
    // what() is "[json.exception.parse_error.101] parse error at line 1, column 2: <why>";
    // keep <why>, the byte offset says where.
    std::string_view why = error.what();
    if (const auto at = why.find("parse error"); at != std::string_view::npos) {
      if (const auto colon = why.find(": ", at); colon != std::string_view::npos) {
        why.remove_prefix(colon + 2);
      }
    }
    throw InputError(std::string(source) + ": invalid JSON at byte " +
                     std::to_string(error.byte) + ": " + std::string(why));
  } catch (const Json::out_of_range& error) {
    // A literal such as 1e400 overflows a double: nlohmann stops at it (error 406) and the
    // callback's stack still says where it was.
    // what() ends "number overflow parsing '1e400'": keep the literal.
    const std::string_view what = error.what();
    const auto open = what.find('\'');
    const auto close = what.rfind('\'');
    const std::string literal =
        open < close ? " (got " + std::string(what.substr(open + 1, close - open - 1)) + ")" : "";
    const std::string path = duplicates.path();
    throw InputError(std::string(source) + ": " + (path.empty() ? "" : path + ": ") +
                     "expected a finite number" + literal);
  } catch (const Json::exception& error) {
    throw InputError(std::string(source) + ": invalid JSON: " + error.what());
  }
}

// A named choice: the value, or an error listing the spellings.
template <typename Enum, typename Parse>
Enum choice(const Field& field, Parse parse, std::string_view what, std::string_view choices) {
  if (!field.json().is_string()) field.fail("expected a string");
  const auto name = field.json().get<std::string>();
  if (const std::optional<Enum> value = parse(name)) return *value;
  field.fail("unknown " + std::string(what) + " \"" + name + "\" (expected " +
             std::string(choices) + ")");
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
    const double f = point.element(1).number();
    if (!curve.empty() && !(u > curve.back().first)) {
      point.element(0).fail("u must increase strictly (previous point has u = " +
                            format_number(curve.back().first) + ")");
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
    settings.falloff =
        choice<Falloff>(*mode, parse_falloff, "mode", "inverse, cutoff, curve or harmonic");
  }
  if (auto power = object.find("power")) settings.power = power->positive_number();
  if (auto normalise = object.find("normalise")) {
    settings.normalisation = choice<Normalisation>(*normalise, parse_normalisation,
                                                   "normalise", "linear, cap, none or softmax");
  }
  if (auto curve = object.find("curve")) settings.curve = read_curve(*curve);
}

WeightConfig read_weights(const Field& field) {
  const Object object(field, {"mode", "power", "normalise", "curve", "mask", "rotation",
                              "stretch", "translation"});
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
      read_weight_settings(Object(*override_field, {"mode", "power", "normalise", "curve"}),
                           *settings);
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
    const Mat4 rest = make_affine(axes, position->vec3());
    check_frame(*axes_field, rest);
    return rest;
  }
  return make_affine(axes, position->vec3());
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
  if (auto scale = object.find("scale")) {
    pose.scale = scale->vec3();
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(pose.scale[static_cast<Eigen::Index>(i)] > 0.0)) {
        scale->element(i).fail("expected a number > 0, got " +
                               format_number(pose.scale[static_cast<Eigen::Index>(i)]));
      }
    }
  }
  if (auto rotate = object.find("rotate")) {
    const Object rotate_object(*rotate, {"axis", "degrees"});
    const Field degrees = rotate_object.require("degrees");
    pose.rotate = AxisAngle{read_axis(rotate_object.require("axis")), degrees.number()};
    if (!(std::abs(pose.rotate->degrees) <= max_degrees)) {
      degrees.fail("expected at most 1e9 degrees either way, got " +
                   format_number(pose.rotate->degrees));
    }
  }
  if (auto translate = object.find("translate")) pose.translate = translate->vec3();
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
  if (!field.json().is_array() || field.json().empty()) {
    field.fail("expected a non-empty array of keys");
  }
  std::vector<std::pair<Key, std::size_t>> keys;  // each key with its index in the file
  for (std::size_t i = 0; i < field.json().size(); ++i) {
    const Field key_field = field.element(i);
    const Object object(key_field, {"frame", "pose"});
    Key key;
    key.frame = object.require("frame").number();
    const Field pose_field = object.require("pose");
    key.pose = read_pose(pose_field, rest);
    check_transform(pose_field, rest, key.pose);
    keys.emplace_back(std::move(key), i);
  }
  std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    return a.first.frame < b.first.frame;
  });
  std::vector<Key> sorted;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0 && keys[i].first.frame == keys[i - 1].first.frame) {
      const auto [first, second] = std::minmax(keys[i - 1].second, keys[i].second);
      field.element(second).member("frame", field.json()[second]["frame"])
          .fail("duplicate frame " + format_number(keys[i].first.frame) + " (also keys[" +
                std::to_string(first) + "])");
    }
    sorted.push_back(std::move(keys[i].first));
  }
  return sorted;
}

ProbeSpec read_probe(const Field& field, std::size_t index) {
  const Object object(field, {"name", "radius", "strength", "constraint_radius", "rest",
                              "pose", "keys"});
  ProbeSpec probe;
  probe.name = "probe" + std::to_string(index);
  if (auto name = object.find("name")) probe.name = name->string();
  if (auto radius = object.find("radius")) probe.radius = radius->positive_number();
  if (auto strength = object.find("strength")) probe.strength = strength->number();
  probe.constraint_radius = probe.radius / 2.0;
  if (auto constraint = object.find("constraint_radius")) {
    probe.constraint_radius = constraint->positive_number();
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

std::vector<ProbeSpec> read_probes(const Field& field) {
  if (!field.json().is_array()) field.fail("expected an array of probes");
  if (field.json().empty()) field.fail("expected at least one probe");
  std::vector<ProbeSpec> probes;
  std::map<std::string, std::size_t> index_of_name;
  for (std::size_t i = 0; i < field.json().size(); ++i) {
    const Field probe_field = field.element(i);
    ProbeSpec probe = read_probe(probe_field, i);
    // Names identify probes in messages and on the command line, so they must be unique,
    // including the defaults "probe<i>" against names given explicitly.
    const auto [it, inserted] = index_of_name.emplace(probe.name, i);
    if (!inserted) {
      Field(probe_field.json(), probe_field.member_path("name"), field.source())
          .fail("duplicate name \"" + probe.name + "\" (also probes[" +
                std::to_string(it->second) + "])");
    }
    probes.push_back(std::move(probe));
  }
  return probes;
}

}  // namespace

Rig parse_rig(std::string_view json_text, std::string_view source) {
  const Json json = parse_json(json_text, source);
  const Field root(json, "", source);
  if (!json.is_object()) root.fail("expected a JSON object at the top level");
  Rig rig;
  // The version is read before the keys are checked, so that a newer file is reported as
  // a newer version rather than as a list of unknown keys.
  if (const auto version = json.find("version"); version != json.end()) {
    const double value = root.member("version", *version).number();
    if (value != 1.0) {
      root.member("version", *version)
          .fail("unsupported version " + format_number(value) + " (expected 1)");
    }
  }
  const Object object(root, {"version", "blend", "weights", "envelope", "fps", "probes"});
  if (auto blend = object.find("blend")) rig.blend = read_blend_mode(*blend);
  if (auto weights = object.find("weights")) rig.weights = read_weights(*weights);
  if (auto envelope = object.find("envelope")) {
    const double value = envelope->number();
    if (!(value >= 0.0 && value <= 1.0)) {
      envelope->fail("expected a number in [0, 1], got " + format_number(value));
    }
    rig.weights.envelope = value;
  }
  if (auto fps = object.find("fps")) rig.fps = fps->positive_number();
  rig.probes = read_probes(object.require("probes"));
  return rig;
}

Rig load_rig(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw IoError(source + ": cannot read: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(source + ": cannot read: " + std::generic_category().message(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(source + ": cannot read");
  return parse_rig(text, source);
}

}  // namespace probedeform
