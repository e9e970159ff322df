// Tests for src/rig/rig_parser.cpp: docs/rig.md read exactly. Each error class is
// checked with its whole message, because the key path in it is the contract: a user
// with a 300-line rig must be told where the mistake is.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "math/probe.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

constexpr const char* source = "test.json";

Rig parse(const std::string& text) { return parse_rig(text, source); }

// The message of the InputError that parsing `text` throws ("" if it parses).
std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

// A rig with one probe whose body is `probe` (a JSON object's members).
std::string one_probe(const std::string& probe) { return R"({"probes": [{)" + probe + "}]}"; }

// ---- Defaults ------------------------------------------------------------------------

// rig.md's defaults, all at once: the smallest valid rig is one probe with nothing in it.
TEST(RigParser, Defaults) {
  const Rig rig = parse(R"({"probes": [{}]})");
  EXPECT_EQ(rig.version, 1);
  EXPECT_EQ(rig.blend, BlendMode::Lie);
  EXPECT_EQ(rig.fps, 24.0);
  EXPECT_EQ(rig.weights.envelope, 1.0);
  EXPECT_FALSE(rig.weights.mask.has_value());
  for (const WeightSettings* settings : {&rig.weights.rotation, &rig.weights.stretch, &rig.weights.translation}) {
    EXPECT_EQ(settings->falloff, Falloff::Inverse);
    EXPECT_EQ(settings->power, 2.0);
    EXPECT_EQ(settings->normalisation, Normalisation::Linear);
  }
  ASSERT_EQ(rig.probes.size(), 1u);
  const ProbeSpec& probe = rig.probes[0];
  EXPECT_EQ(probe.name, "probe0");
  EXPECT_EQ(probe.radius, 1.0);
  EXPECT_EQ(probe.strength, 1.0);
  EXPECT_EQ(probe.constraint_radius, 0.5);
  EXPECT_EQ(probe.rest, Mat4::Identity());
  EXPECT_FALSE(probe.pose.matrix.has_value());
  EXPECT_FALSE(probe.pose.rotate.has_value());
  EXPECT_EQ(probe.pose.scale, Vec3::Ones());
  EXPECT_EQ(probe.pose.translate, Vec3::Zero());
  EXPECT_TRUE(probe.keys.empty());
}

// The constraint radius follows the probe's own radius when not given, not the default 1.
TEST(RigParser, ConstraintRadiusDefaultsToHalfTheRadius) {
  const Rig rig = parse(R"({"probes": [{"radius": 3}, {"radius": 3, "constraint_radius": 2}]})");
  EXPECT_EQ(rig.probes[0].constraint_radius, 1.5);
  EXPECT_EQ(rig.probes[1].constraint_radius, 2.0);
}

// Default names count from 0 by position, given names are kept.
TEST(RigParser, DefaultNamesUseTheIndex) {
  const Rig rig = parse(R"({"probes": [{}, {"name": "tip"}, {}]})");
  EXPECT_EQ(rig.probes[0].name, "probe0");
  EXPECT_EQ(rig.probes[1].name, "tip");
  EXPECT_EQ(rig.probes[2].name, "probe2");
}

// The example of rig.md itself (with its placeholder matrix filled in) parses.
TEST(RigParser, SpecExampleParses) {
  const Rig rig = parse(R"({
    "version": 1, "blend": "lie",
    "weights": { "mode": "inverse", "power": 2, "normalise": "linear",
                 "curve": [[0, 1], [0.5, 0.8], [1, 0]], "mask": "mask" },
    "envelope": 1.0,
    "probes": [
      { "name": "tip", "radius": 1.0, "strength": 1.0, "constraint_radius": 0.5,
        "rest": { "position": [0, 0, 2], "axes": [[1,0,0], [0,1,0], [0,0,1]] },
        "pose": { "translate": [0.5, 0, 0], "rotate": { "axis": [0, 0, 1], "degrees": 720 },
                  "scale": [1, 1, 1] } },
      { "name": "base", "rest": { "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1] },
        "keys": [ { "frame": 1,  "pose": { "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1] } },
                  { "frame": 48, "pose": { "rotate": { "axis": [1,0,0], "degrees": 90 } } } ] }
    ]})");
  ASSERT_EQ(rig.probes.size(), 2u);
  EXPECT_EQ(rig.weights.mask, "mask");
  EXPECT_EQ(rig.weights.rotation.curve.size(), 3u);
  EXPECT_EQ(rig.probes[0].pose.rotate->degrees, 720.0);
  EXPECT_EQ(rig.probes[1].keys.size(), 2u);
}

// ---- Values read correctly -------------------------------------------------------------

// Files are row-major (math.md "Conventions"): elements 3, 7, 11 are the translation.
TEST(RigParser, MatrixIsRowMajor) {
  const Rig rig = parse(one_probe(R"("rest": {"matrix": [0,-1,0,5, 1,0,0,6, 0,0,1,7, 0,0,0,1]})"));
  const Mat4& rest = rig.probes[0].rest;
  EXPECT_EQ(translation_part(rest), Vec3(5, 6, 7));
  EXPECT_EQ(rest(0, 1), -1.0);  // row 0, column 1: the y axis points along -x
  EXPECT_EQ(rest.col(1).head<3>(), Vec3(-1, 0, 0));
}

// "axes" are the columns of L(M0): the probe's own x, y, z axes.
TEST(RigParser, AxesAreColumns) {
  const Rig rig = parse(one_probe(R"("rest": {"position": [1, 2, 3], "axes": [[0,1,0], [-1,0,0], [0,0,2]]})"));
  const Mat4& rest = rig.probes[0].rest;
  EXPECT_EQ(rest.col(0).head<3>(), Vec3(0, 1, 0));
  EXPECT_EQ(rest.col(1).head<3>(), Vec3(-1, 0, 0));
  EXPECT_EQ(rest.col(2).head<3>(), Vec3(0, 0, 2));
  EXPECT_EQ(translation_part(rest), Vec3(1, 2, 3));
  EXPECT_EQ(rest.row(3), Eigen::RowVector4d(0, 0, 0, 1));
}

// Without axes, position alone gives world axes.
TEST(RigParser, PositionAloneHasWorldAxes) {
  const Rig rig = parse(one_probe(R"("rest": {"position": [1, 2, 3]})"));
  EXPECT_EQ(linear_part(rig.probes[0].rest), Mat3::Identity());
  EXPECT_EQ(translation_part(rig.probes[0].rest), Vec3(1, 2, 3));
}

// The rotation axis is stored unit length, so that axis · radians is the stated angle.
TEST(RigParser, RotationAxisIsNormalised) {
  const Rig rig = parse(one_probe(R"("pose": {"rotate": {"axis": [0, 3, 4], "degrees": 30}})"));
  const AxisAngle& rotate = *rig.probes[0].pose.rotate;
  EXPECT_NEAR(rotate.axis.norm(), 1.0, 1e-15);
  EXPECT_NEAR(rotate.axis.y(), 0.6, 1e-15);
  EXPECT_EQ(rotate.degrees, 30.0);
  // A tiny axis is still a direction (it is scaled before it is normalised).
  const Rig tiny = parse(one_probe(R"("pose": {"rotate": {"axis": [0, 0, 1e-300], "degrees": 1}})"));
  EXPECT_EQ(tiny.probes[0].pose.rotate->axis, Vec3::UnitZ());
}

// Per-component overrides change only the keys they give; the rest come from the common
// weights, not from the built-in defaults.
TEST(RigParser, ComponentOverridesInheritTheCommonSettings) {
  const Rig rig = parse(R"({"probes": [{}], "weights": {
      "mode": "cutoff", "power": 3, "normalise": "cap", "curve": [[0, 1], [2, 0]],
      "rotation": {"power": 5},
      "translation": {"mode": "curve", "curve": [[0, 0.5], [1, 0.25]], "normalise": "none"}}})");
  const WeightConfig& w = rig.weights;
  EXPECT_EQ(w.stretch.falloff, Falloff::Cutoff);  // no override: the common settings
  EXPECT_EQ(w.stretch.power, 3.0);
  EXPECT_EQ(w.stretch.normalisation, Normalisation::Cap);
  EXPECT_EQ(w.rotation.falloff, Falloff::Cutoff);  // inherited
  EXPECT_EQ(w.rotation.power, 5.0);                // overridden
  EXPECT_EQ(w.rotation.normalisation, Normalisation::Cap);
  EXPECT_EQ(w.rotation.curve, (std::vector<std::pair<double, double>>{{0, 1}, {2, 0}}));
  EXPECT_EQ(w.translation.falloff, Falloff::Curve);
  EXPECT_EQ(w.translation.power, 3.0);  // inherited
  EXPECT_EQ(w.translation.normalisation, Normalisation::None);
  EXPECT_EQ(w.translation.curve, (std::vector<std::pair<double, double>>{{0, 0.5}, {1, 0.25}}));
  EXPECT_FALSE(w.components_equal());
  // Without overrides the three components are one ramp.
  EXPECT_TRUE(parse(R"({"probes": [{}], "weights": {"power": 4}})").weights.components_equal());
}

// Every mode and normalisation spelling is accepted (the weights layer decides what they
// mean), and so is every blend mode.
TEST(RigParser, AllNamedChoicesParse) {
  for (const char* mode : {"inverse", "cutoff", "curve", "harmonic"}) {
    const Rig rig = parse(std::string(R"({"probes": [{}], "weights": {"mode": ")") + mode + "\"}}");
    EXPECT_EQ(falloff_name(rig.weights.rotation.falloff), mode);
  }
  for (const char* normalise : {"linear", "cap", "none", "softmax"}) {
    const Rig rig = parse(std::string(R"({"probes": [{}], "weights": {"normalise": ")") + normalise + "\"}}");
    EXPECT_EQ(normalisation_name(rig.weights.rotation.normalisation), normalise);
  }
  for (const BlendMode mode : all_blend_modes()) {
    const Rig rig = parse(std::string(R"({"probes": [{}], "blend": ")") + std::string(blend_mode_name(mode)) + "\"}");
    EXPECT_EQ(rig.blend, mode);
  }
}

// Keys are stored in time order whatever order the file gives them in, because the key
// walk (branch continuity) goes in time order.
TEST(RigParser, KeysAreSortedByFrame) {
  const Rig rig = parse(one_probe(R"("keys": [
      {"frame": 10, "pose": {"translate": [10, 0, 0]}},
      {"frame": -2.5, "pose": {"translate": [-2.5, 0, 0]}},
      {"frame": 3, "pose": {"translate": [3, 0, 0]}}])"));
  const auto& keys = rig.probes[0].keys;
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[0].frame, -2.5);
  EXPECT_EQ(keys[1].frame, 3.0);
  EXPECT_EQ(keys[2].frame, 10.0);
  for (const Key& key : keys) EXPECT_EQ(key.pose.translate.x(), key.frame);  // poses moved along
}

TEST(RigParser, OtherTopLevelValues) {
  const Rig rig = parse(R"({"version": 1, "blend": "dq", "envelope": 0, "fps": 30,
                            "probes": [{"strength": 0}]})");
  EXPECT_EQ(rig.blend, BlendMode::Dq);
  EXPECT_EQ(rig.weights.envelope, 0.0);  // the closed interval [0, 1]
  EXPECT_EQ(rig.fps, 30.0);
  EXPECT_EQ(rig.probes[0].strength, 0.0);  // a probe without influence is allowed
  EXPECT_TRUE(rig.attributes.empty());
}

// ---- Unknown keys: one test per level ------------------------------------------------

TEST(RigParserErrors, UnknownKeyAtTopLevel) {
  EXPECT_EQ(error_of(R"({"probes": [{}], "blnd": "lie"})"), "test.json: blnd: unknown key");
  // envelope lives at the top level, not in weights
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"envelope": 1}})"), "test.json: weights.envelope: unknown key");
}

TEST(RigParserErrors, UnknownKeyInWeights) {
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"mod": "inverse"}})"), "test.json: weights.mod: unknown key");
  // An override has the ramp keys only: a mask is per rig, not per component.
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"rotation": {"mask": "m"}}})"),
            "test.json: weights.rotation.mask: unknown key");
}

TEST(RigParserErrors, UnknownKeyInProbe) {
  EXPECT_EQ(error_of(R"({"probes": [{}, {"radus": 2}]})"), "test.json: probes[1].radus: unknown key");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"positon": [0, 0, 0]})")), "test.json: probes[0].rest.positon: unknown key");
}

TEST(RigParserErrors, UnknownKeyInPose) {
  EXPECT_EQ(error_of(R"({"probes": [{}, {"pose": {"rotat": {}}}]})"), "test.json: probes[1].pose.rotat: unknown key");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"rotate": {"axis": [0,0,1], "angle": 3}})")),
            "test.json: probes[0].pose.rotate.angle: unknown key");
}

TEST(RigParserErrors, UnknownKeyInKey) {
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 1, "pose": {}}, {"frame": 2, "pos": {}}])")),
            "test.json: probes[0].keys[1].pos: unknown key");
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 1, "pose": {"scal": [1,1,1]}}])")),
            "test.json: probes[0].keys[0].pose.scal: unknown key");
}

// ---- Types and ranges -------------------------------------------------------------------

TEST(RigParserErrors, WrongType) {
  EXPECT_EQ(error_of(R"({"probes": [{}, {}, {"pose": {"rotate": {"axis": [0,0,1], "degrees": "90"}}}]})"),
            "test.json: probes[2].pose.rotate.degrees: expected a number");
  // JSON booleans are not numbers, even though C++ would convert them.
  EXPECT_EQ(error_of(one_probe(R"("radius": true)")), "test.json: probes[0].radius: expected a number");
  EXPECT_EQ(error_of(one_probe(R"("name": 7)")), "test.json: probes[0].name: expected a string");
  EXPECT_EQ(error_of(one_probe(R"("pose": [1, 2])")), "test.json: probes[0].pose: expected an object");
  EXPECT_EQ(error_of(R"({"probes": {}})"), "test.json: probes: expected an array of probes");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"mask": 1}})"), "test.json: weights.mask: expected a string");
  EXPECT_EQ(error_of(R"({"probes": [{}], "blend": 1})"), "test.json: blend: expected a string");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0, 0]})")),
            "test.json: probes[0].rest.position: expected an array of 3 numbers");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0, null, 0]})")),
            "test.json: probes[0].rest.position[1]: expected a number");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1, 0, 0]})")),
            "test.json: probes[0].rest.matrix: expected an array of 16 numbers (a row-major 4x4 "
            "matrix)");
  EXPECT_EQ(error_of("[]"), "test.json: expected a JSON object at the top level");
}

// 1e400 is valid JSON but overflows to Inf when read: it must not reach the maths.
TEST(RigParserErrors, OverflowingNumberIsNotFinite) {
  EXPECT_EQ(error_of(one_probe(R"("strength": 1e400)")),
            "test.json: probes[0].strength: expected a finite number (got 1e400)");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"translate": [0, -1e999, 0]})")),
            "test.json: probes[0].pose.translate[1]: expected a finite number (got -1e999)");
}

TEST(RigParserErrors, OutOfRangeValues) {
  EXPECT_EQ(error_of(R"({"version": 2, "probes": [{}]})"), "test.json: version: unsupported version 2 (expected 1)");
  // The version is checked first: a newer file is reported as newer, not as unknown keys.
  EXPECT_EQ(error_of(R"({"version": 2, "probes": [{}], "new_key": 1})"),
            "test.json: version: unsupported version 2 (expected 1)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "blend": "lei"})"),
            "test.json: blend: unknown blend mode \"lei\" (expected lie, lie-origin, se3, log3, "
            "log4, quat, dq or linear)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"mode": "gauss"}})"),
            "test.json: weights.mode: unknown mode \"gauss\" (expected inverse, cutoff, curve or "
            "harmonic)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"stretch": {"normalise": "max"}}})"),
            "test.json: weights.stretch.normalise: unknown normalise \"max\" (expected linear, "
            "cap, none or softmax)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"power": 0}})"),
            "test.json: weights.power: expected a number > 0, got 0");
  EXPECT_EQ(error_of(R"({"probes": [{}], "envelope": 1.5})"),
            "test.json: envelope: expected a number in [0, 1], got 1.5");
  EXPECT_EQ(error_of(R"({"probes": [{}], "fps": -24})"), "test.json: fps: expected a number in (0, 1e6], got -24");
  EXPECT_EQ(error_of(one_probe(R"("radius": 0)")),
            "test.json: probes[0].radius: expected a number in [1e-15, 1e15], got 0");
  EXPECT_EQ(error_of(one_probe(R"("constraint_radius": -1)")),
            "test.json: probes[0].constraint_radius: expected a number in [1e-15, 1e15], got -1");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"scale": [1, 0, 1]})")),
            "test.json: probes[0].pose.scale[1]: expected a number in [1e-15, 1e15], got 0");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"rotate": {"axis": [0, 0, 0], "degrees": 9}})")),
            "test.json: probes[0].pose.rotate.axis: expected a nonzero axis");
  // Beyond 1e9 degrees an angle's branch is lost in its own rounding (and 1e300 degrees
  // once hung the branch search).
  EXPECT_EQ(error_of(one_probe(R"("pose": {"rotate": {"axis": [0, 0, 1], "degrees": -1e300}})")),
            "test.json: probes[0].pose.rotate.degrees: expected at most 1e9 degrees either way, "
            "got -1e+300");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"rotate": {"axis": [0, 0, 1], "degrees": 1e9}})")), "");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"rotate": {"axis": [0, 0, 1]}})")),
            "test.json: probes[0].pose.rotate.degrees: missing");
  EXPECT_EQ(error_of(one_probe(R"("name": "")")), "test.json: probes[0].name: expected a non-empty string");
}

TEST(RigParserErrors, EmptyOrMissingProbes) {
  EXPECT_EQ(error_of(R"({"probes": []})"), "test.json: probes: expected at least one probe");
  EXPECT_EQ(error_of(R"({"version": 1})"), "test.json: probes: missing");
}

// ---- Frames ------------------------------------------------------------------------------

// det L < 0: a mirror image, which no rotation and stretch can reach (math.md, Aff+(3)).
TEST(RigParserErrors, MirroredRest) {
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0,0,0], "axes": [[1,0,0], [0,0,1], [0,1,0]]})")),
            "test.json: probes[0].rest.axes: mirrored frame (det < 0)");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
            "test.json: probes[0].rest.matrix: mirrored frame (det < 0)");
}

TEST(RigParserErrors, MirroredPoseAndKey) {
  EXPECT_EQ(error_of(one_probe(R"("pose": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,-1,0, 0,0,0,1]})")),
            "test.json: probes[0].pose.matrix: mirrored frame (det < 0)");
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 1, "pose": {}},
      {"frame": 2, "pose": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,-1,0, 0,0,0,1]}}])")),
            "test.json: probes[0].keys[1].pose.matrix: mirrored frame (det < 0)");
}

// det L = 0 exactly, and nearly: two axes 1e-13 radians apart span no volume to speak of.
TEST(RigParserErrors, SingularPoseMatrix) {
  EXPECT_EQ(error_of(one_probe(R"("pose": {"matrix": [1,1,0,0, 0,0,0,0, 0,0,1,0, 0,0,0,1]})")),
            "test.json: probes[0].pose.matrix: singular frame");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"matrix": [1,1,0,0, 0,1e-13,0,0, 0,0,1,0, 0,0,0,1]})")),
            "test.json: probes[0].pose.matrix: singular frame");
  // The test is relative: a small but well-shaped frame is fine.
  EXPECT_EQ(error_of(one_probe(R"("pose": {"matrix": [1e-9,0,0,0, 0,1e-9,0,0, 0,0,1e-9,0, 0,0,0,1]})")), "");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0,0,0], "axes": [[1,0,0], [0,1,0], [0,0,0]]})")),
            "test.json: probes[0].rest.axes: singular frame");
  // A rest frame of axes 1e-200 long is finite, but its det underflows to 0.
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0,0,0], "axes": [[1e-200,0,0], [0,1e-200,0], [0,0,1e-200]]})")),
            "test.json: probes[0].rest.axes: singular frame");
}

// A rest frame of size 1e-100 and a pose stretched 1e250 are each valid frames, but
// A = M M0^-1 would be 1e350.
TEST(RigParserErrors, TransformOverflow) {
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1e-100,0,0,0, 0,1e-100,0,0, 0,0,1e-100,0, 0,0,0,1]},
      "pose": {"matrix": [1e250,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
            "test.json: probes[0].pose: probe transform out of range, a stretch beyond 1e15 "
            "either way or not finite");
  // Two frames 1e10 and 1e-10 in size, each fine, make a stretch of 1e20.
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1e-10,0,0,0, 0,1e-10,0,0, 0,0,1e-10,0, 0,0,0,1]},
      "pose": {"matrix": [1e10,0,0,0, 0,1e10,0,0, 0,0,1e10,0, 0,0,0,1]})")),
            "test.json: probes[0].pose: probe transform out of range, a stretch beyond 1e15 "
            "either way or not finite");
  // Each frame is fine, but the probe stretches x 1e8 times and y 1e-8 times: 1e16 apart,
  // past the digits a double has to tell the small stretch from rounding.
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 1, "pose": {}},
      {"frame": 2, "pose": {"scale": [1e8, 1e-8, 1]}}])")),
            "test.json: probes[0].keys[1].pose: probe transform ill-conditioned, its stretches "
            "differ by more than 1e12");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"scale": [1e6, 1e-6, 1]})")), "");
}

TEST(RigParserErrors, BadLastRow) {
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]})")),
            "test.json: probes[0].rest.matrix: last row must be 0 0 0 1");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,2]})")),
            "test.json: probes[0].pose.matrix: last row must be 0 0 0 1");
}

// Exclusive forms: a matrix states the whole frame, so anything beside it is ambiguous.
TEST(RigParserErrors, ExclusiveKeys) {
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "position": [0,0,0]})")),
            "test.json: probes[0].rest: matrix excludes position and axes");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"axes": [[1,0,0], [0,1,0], [0,0,1]]})")),
            "test.json: probes[0].rest: expected matrix, or position with optional axes");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "translate": [1,0,0]})")),
            "test.json: probes[0].pose: matrix excludes scale, rotate and translate");
  EXPECT_EQ(error_of(one_probe(R"("pose": {}, "keys": [{"frame": 1, "pose": {}}])")),
            "test.json: probes[0].keys: exclusive with pose");
}

TEST(RigParserErrors, BadKeys) {
  EXPECT_EQ(error_of(one_probe(R"("keys": [])")), "test.json: probes[0].keys: expected a non-empty array of keys");
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"pose": {}}])")), "test.json: probes[0].keys[0].frame: missing");
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 1}])")), "test.json: probes[0].keys[0].pose: missing");
  // Two poses at one frame: which one holds is undefined, so it is an error, reported at
  // the later key in the file.
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 4, "pose": {}}, {"frame": 1, "pose": {}},
                                           {"frame": 4, "pose": {}}])")),
            "test.json: probes[0].keys[2].frame: duplicate frame 4 (also keys[0])");
}

TEST(RigParserErrors, InvalidJson) {
  // '}' after the comma is byte 15 (nlohmann counts the last byte read, from 1).
  EXPECT_EQ(error_of(R"({"version": 1,})").rfind("test.json: invalid JSON at byte 15: ", 0), 0u)
      << error_of(R"({"version": 1,})");
  EXPECT_EQ(error_of("").rfind("test.json: invalid JSON at byte ", 0), 0u);
  EXPECT_EQ(error_of("{\"probes\": [{}]} x").rfind("test.json: invalid JSON at byte 18: ", 0), 0u)
      << error_of("{\"probes\": [{}]} x");
}

// nlohmann would keep the last of two equal keys; a doubled key is reported instead.
TEST(RigParserErrors, DuplicateJsonKey) {
  EXPECT_EQ(error_of(R"({"probes": [{}, {"radius": 1, "radius": 2}]})"), "test.json: probes[1].radius: duplicate key");
  EXPECT_EQ(error_of(R"({"probes": [{}], "probes": [{}]})"), "test.json: probes: duplicate key");
  EXPECT_EQ(error_of(one_probe(
                R"("keys": [{"frame": 1, "pose": {}}, {"frame": 2, "pose": {"scale": [1,1,1], "scale": [2,2,2]}}])")),
            "test.json: probes[0].keys[1].pose.scale: duplicate key");
  // The same key in different objects is fine.
  EXPECT_EQ(error_of(R"({"probes": [{"radius": 1}, {"radius": 2}]})"), "");
}

TEST(RigParserErrors, DuplicateNames) {
  EXPECT_EQ(error_of(R"({"probes": [{"name": "tip"}, {"name": "base"}, {"name": "tip"}]})"),
            "test.json: probes[2].name: duplicate name \"tip\" (also probes[0])");
  // A default name counts too: the second probe would also be "probe0".
  EXPECT_EQ(error_of(R"({"probes": [{}, {"name": "probe0"}]})"),
            "test.json: probes[1].name: duplicate name \"probe0\" (also probes[0])");
}

// Probes are read as they stream in, but errors come in the order of a rig read whole:
// the version, the top-level keys and values, then the probes in file order (a name
// repeated before a bad probe is the error, and a bad probe before a repeat).
TEST(RigParserErrors, ErrorsComeInFileOrderWhateverTheKeyOrder) {
  EXPECT_EQ(error_of(R"({"probes": [{"radus": 1}], "version": 2})"),
            "test.json: version: unsupported version 2 (expected 1)");
  EXPECT_EQ(error_of(R"({"probes": [{"radus": 1}], "blnd": "lie"})"), "test.json: blnd: unknown key");
  EXPECT_EQ(error_of(R"({"probes": [{"radus": 1}], "fps": 0})"),
            "test.json: fps: expected a number in (0, 1e6], got 0");
  EXPECT_EQ(error_of(R"({"probes": [{"name": "a"}, {"name": "a"}, {"radius": -1}]})"),
            "test.json: probes[1].name: duplicate name \"a\" (also probes[0])");
  EXPECT_EQ(error_of(R"({"probes": [{"name": "a"}, {"radius": -1}, {"name": "a"}]})"),
            "test.json: probes[1].radius: expected a number in [1e-15, 1e15], got -1");
  // The earliest repeat in file order, whichever name it is.
  EXPECT_EQ(error_of(R"({"probes": [{"name": "b"}, {"name": "a"}, {"name": "a"}, {"name": "b"}]})"),
            "test.json: probes[2].name: duplicate name \"a\" (also probes[1])");
  EXPECT_EQ(error_of(R"({"probes": [{"name": "probe2"}, {}, {}]})"),
            "test.json: probes[2].name: duplicate name \"probe2\" (also probes[0])");
}

// Many probes of one name: the second is named, and the check stays linear-ish (a
// pairwise comparison of 100k equal names would not finish).
TEST(RigParserErrors, ManyEqualNames) {
  std::string text = R"({"probes": [)";
  for (int i = 0; i < 100'000; ++i) text += std::string(i ? "," : "") + R"({"name": "same"})";
  EXPECT_EQ(error_of(text + "]}"), "test.json: probes[1].name: duplicate name \"same\" (also probes[0])");
}

TEST(RigParserErrors, CurveNotIncreasing) {
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"curve": [[0, 1], [0.5, 0.8], [0.5, 0]]}})"),
            "test.json: weights.curve[2][0]: u must increase strictly (previous point has u = 0.5)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"curve": [[0, 1]]}})"),
            "test.json: weights.curve: expected an array of at least 2 [u, f] points");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"rotation": {"curve": [[1, 1], [0, 0]]}}})"),
            "test.json: weights.rotation.curve[1][0]: u must increase strictly (previous point "
            "has u = 1)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"curve": [[0, 1], [1]]}})"),
            "test.json: weights.curve[1]: expected an array of 2 numbers [u, f]");
}

// ---- Bounds that keep results finite ------------------------------------------------------

// A negative strength would turn a probe's pull into a push past every other probe, and
// 1e308 overflowed the reference's weight sums to NaN: both are refused, naming the key.
TEST(RigParserBounds, Strength) {
  EXPECT_EQ(error_of(R"({"probes": [{}, {"strength": -2}]})"),
            "test.json: probes[1].strength: expected a number in [0, 1e15], got -2");
  EXPECT_EQ(error_of(one_probe(R"("strength": 1e308)")),
            "test.json: probes[0].strength: expected a number in [0, 1e15], got 1e+308");
  EXPECT_EQ(error_of(one_probe(R"("strength": 1e15)")), "");
}

// Every place a position or translation is written: translate 1e200 gave inf on the float
// backends.
TEST(RigParserBounds, PositionsAndTranslations) {
  EXPECT_EQ(error_of(one_probe(R"("pose": {"translate": [1e200, 0, 0]})")),
            "test.json: probes[0].pose.translate[0]: expected a number in [-1e15, 1e15], got 1e+200");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0, -2e15, 0]})")),
            "test.json: probes[0].rest.position[1]: expected a number in [-1e15, 1e15], got -2e+15");
  EXPECT_EQ(error_of(one_probe(R"("rest": {"position": [0, 0, 1e16], "axes": [[1,0,0], [0,1,0], [0,0,1]]})")),
            "test.json: probes[0].rest.position[2]: expected a number in [-1e15, 1e15], got 1e+16");
  // Elements 3, 7 and 11 of a matrix are its translation.
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1,0,0,0, 0,1,0,1e20, 0,0,1,0, 0,0,0,1]})")),
            "test.json: probes[0].rest.matrix[7]: expected a number in [-1e15, 1e15], got 1e+20");
  EXPECT_EQ(
      error_of(one_probe(R"("keys": [{"frame": 1, "pose": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,-1e16, 0,0,0,1]}}])")),
      "test.json: probes[0].keys[0].pose.matrix[11]: expected a number in [-1e15, 1e15], got -1e+16");
  // The linear part of a matrix is bounded by the transform's stretches, not entry by entry.
  EXPECT_EQ(error_of(one_probe(R"("rest": {"matrix": [1e20,0,0,1e15, 0,1e20,0,0, 0,0,1e20,-1e15, 0,0,0,1]},
      "pose": {"matrix": [1e20,0,0,0, 0,1e20,0,0, 0,0,1e20,0, 0,0,0,1]})")),
            "");
}

TEST(RigParserBounds, ScalesRadiiFramesFpsCurves) {
  EXPECT_EQ(error_of(one_probe(R"("pose": {"scale": [2e15, 1, 1]})")),
            "test.json: probes[0].pose.scale[0]: expected a number in [1e-15, 1e15], got 2e+15");
  // The first element out of range is named, not the last.
  EXPECT_EQ(error_of(one_probe(R"("pose": {"scale": [1e-200, 1e-200, 1e-200]})")),
            "test.json: probes[0].pose.scale[0]: expected a number in [1e-15, 1e15], got 1e-200");
  EXPECT_EQ(error_of(one_probe(R"("pose": {"scale": [1e15, 1e15, 1e15]})")), "");
  EXPECT_EQ(error_of(one_probe(R"("radius": 1e16)")),
            "test.json: probes[0].radius: expected a number in [1e-15, 1e15], got 1e+16");
  EXPECT_EQ(error_of(one_probe(R"("constraint_radius": 1e-16)")),
            "test.json: probes[0].constraint_radius: expected a number in [1e-15, 1e15], got 1e-16");
  EXPECT_EQ(error_of(one_probe(R"("keys": [{"frame": 1e300, "pose": {}}])")),
            "test.json: probes[0].keys[0].frame: expected a number in [-1e15, 1e15], got 1e+300");
  EXPECT_EQ(error_of(R"({"probes": [{}], "fps": 1e7})"), "test.json: fps: expected a number in (0, 1e6], got 1e+07");
  EXPECT_EQ(error_of(R"({"probes": [{}], "fps": 0})"), "test.json: fps: expected a number in (0, 1e6], got 0");
  EXPECT_EQ(error_of(R"({"probes": [{}], "fps": 1e6})"), "");
  EXPECT_EQ(error_of(R"({"probes": [{}], "weights": {"curve": [[0, 1], [1, 1e300]]}})"),
            "test.json: weights.curve[1][1]: expected a number in [-1e15, 1e15], got 1e+300");
}

// The bounds' promise (rig.hpp): a probe at every extreme at once still maps a cache point
// within 1e15 of the origin to a point float can hold, and its squared distance to the
// centre is finite in float too.
TEST(RigParserBounds, AtTheBoundsAFarPointStaysFiniteInFloat) {
  const Rig rig = parse(one_probe(R"("radius": 1e15, "strength": 1e15,
      "rest": {"position": [1e15, 1e15, 1e15]},
      "pose": {"scale": [1e15, 1e15, 1e15], "rotate": {"axis": [1, 1, 0], "degrees": 45},
               "translate": [-1e15, -1e15, -1e15]})"));
  const std::vector<ProbeAtFrame> probes = evaluate_rig(rig, 1.0);
  ASSERT_EQ(probes.size(), 1u);
  const Mat4 transform = compose(probes[0].parameters);
  for (const Vec3& x : {Vec3(-1e15, -1e15, -1e15), Vec3(1e15, -1e15, 1e15), Vec3(0, 0, 0)}) {
    const Vec3 y = (transform * x.homogeneous()).head<3>();
    const Vec3 d = x - probes[0].parameters.centre;
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isfinite(static_cast<float>(y[i]))) << y.transpose();
    EXPECT_TRUE(std::isfinite(static_cast<float>(d.squaredNorm())));
    EXPECT_TRUE(std::isfinite(static_cast<float>(probes[0].strength * probes[0].radius)));
  }
}

// ---- Keys that begin with '_' ---------------------------------------------------------------

// Notes are ignored at any level, whatever their value holds (rig.md); every other unknown
// key is still an error.
TEST(RigParserNotes, UnderscoreKeysAreIgnoredAtAnyLevel) {
  const Rig rig = parse(R"({"_comment": "a rig with notes", "_": 1,
      "weights": {"_why": ["inverse", 2], "power": 3, "rotation": {"_note": null}},
      "attributes": {"_note": "not an attribute", "v": "vector"},
      "probes": [{"_note": {"radius": "not read", "_deeper": [{"x": 1}]}, "radius": 2,
                  "rest": {"_": 0, "position": [1, 2, 3]},
                  "keys": [{"_k": true, "frame": 1, "pose": {"_p": 1, "translate": [1, 0, 0],
                             "rotate": {"_r": 1, "axis": [0, 0, 1], "degrees": 5}}}]}]})");
  EXPECT_EQ(rig.weights.rotation.power, 3.0);
  EXPECT_EQ(rig.probes.at(0).radius, 2.0);
  EXPECT_EQ(translation_part(rig.probes[0].rest), Vec3(1, 2, 3));
  ASSERT_EQ(rig.probes[0].keys.size(), 1u);
  EXPECT_EQ(rig.probes[0].keys[0].pose.rotate->degrees, 5.0);
  EXPECT_EQ(rig.attributes, (std::vector<RigAttribute>{{"v", AttributeType::Vector}}));
  // A note may be repeated: it is not read, so neither copy can be the wrong one.
  EXPECT_EQ(error_of(R"({"_c": 1, "_c": 2, "probes": [{}]})"), "");
  // Without the underscore it is a typo like any other.
  EXPECT_EQ(error_of(R"({"comment": "x", "probes": [{}]})"), "test.json: comment: unknown key");
  EXPECT_EQ(error_of(one_probe(R"("note_": 1)")), "test.json: probes[0].note_: unknown key");
  // Keys after a note are still checked, in its object and beyond it.
  EXPECT_EQ(error_of(R"({"probes": [{"_n": {}, "radius": 1, "radius": 2}]})"),
            "test.json: probes[0].radius: duplicate key");
  EXPECT_EQ(error_of(R"({"probes": [{"_n": [1, 2], "radus": 1}]})"), "test.json: probes[0].radus: unknown key");
}

// The first unknown key in the file's order is the one named.
TEST(RigParserNotes, UnknownKeysAreReportedInFileOrder) {
  EXPECT_EQ(error_of(R"({"probes": [{"zeta": 1, "alpha": 2}]})"), "test.json: probes[0].zeta: unknown key");
}

// ---- Attributes -----------------------------------------------------------------------------

TEST(RigParserAttributes, EveryTypeInFileOrder) {
  const Rig rig = parse(R"({"probes": [{}], "attributes": {"v": "vector", "N": "normal",
      "orient": "quaternion", "rot": "quaternion-wxyz", "transform": "matrix", "rest": "point",
      "Cd": "none"}})");
  EXPECT_EQ(rig.attributes, (std::vector<RigAttribute>{{"v", AttributeType::Vector},
                                                       {"N", AttributeType::Normal},
                                                       {"orient", AttributeType::QuaternionXyzw},
                                                       {"rot", AttributeType::QuaternionWxyz},
                                                       {"transform", AttributeType::Matrix},
                                                       {"rest", AttributeType::Point},
                                                       {"Cd", AttributeType::None}}));
  EXPECT_TRUE(parse(R"({"probes": [{}], "attributes": {}})").attributes.empty());
}

TEST(RigParserAttributes, Errors) {
  EXPECT_EQ(error_of(R"({"probes": [{}], "attributes": {"v": "vector", "up": "vec"}})"),
            "test.json: attributes.up: unknown attribute type \"vec\" (expected point, vector, "
            "normal, quaternion, quaternion-wxyz, matrix or none)");
  EXPECT_EQ(error_of(R"({"probes": [{}], "attributes": {"v": 3}})"), "test.json: attributes.v: expected a string");
  EXPECT_EQ(error_of(R"({"probes": [{}], "attributes": ["v"]})"),
            "test.json: attributes: expected an object of \"NAME\": \"TYPE\"");
  EXPECT_EQ(error_of(R"({"probes": [{}], "attributes": {"": "vector"}})"),
            "test.json: attributes.: expected a non-empty attribute name");
  EXPECT_EQ(error_of(R"({"probes": [{}], "attributes": {"v": "vector", "v": "none"}})"),
            "test.json: attributes.v: duplicate key");
}

TEST(AttributeType, NamesRoundTrip) {
  for (const AttributeType type : all_attribute_types()) {
    EXPECT_EQ(parse_attribute_type(attribute_type_name(type)), type);
  }
  EXPECT_EQ(all_attribute_types().size(), 7u);
  EXPECT_FALSE(parse_attribute_type("Vector").has_value());  // spellings are exact
}

// ---- Files -------------------------------------------------------------------------------

TEST(LoadRig, ReadsAFileAndNamesItInMessages) {
  const std::filesystem::path folder = PROBEDEFORM_TEST_TMP;
  std::filesystem::create_directories(folder);
  const std::filesystem::path path = folder / "load_rig.json";
  { std::ofstream(path) << R"({"probes": [{"name": "only", "radius": 2}]})"; }
  const Rig rig = load_rig(path);
  EXPECT_EQ(rig.probes.at(0).name, "only");
  { std::ofstream(path) << R"({"probes": [{"radius": -2}]})"; }
  try {
    load_rig(path);
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              path.string() + ": probes[0].radius: expected a number in [1e-15, 1e15], got -2");
  }
  // A missing file is the operating system's refusal, not a malformed rig.
  EXPECT_THROW(load_rig(folder / "no_such_rig.json"), IoError);
  EXPECT_THROW(load_rig(folder), IoError);
}

}  // namespace
}  // namespace probedeform
