// Tests for src/rig/rig_evaluate.cpp: a rig at a frame. The branch of ω must come from the
// rig alone (math.md "Parameters"), so several tests turn past 180 degrees, where the
// principal log would give a different, wrong answer.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "math/probe.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

constexpr double pi = std::numbers::pi;
constexpr double tolerance = 1e-12;

Rig parse(const std::string& text) { return parse_rig(text, "test.json"); }

// ω of the only probe of `rig` at `frame`.
Vec3 omega_at(const Rig& rig, double frame) { return evaluate_rig(rig, frame).at(0).parameters.omega; }

// A row-major matrix literal for a rotation of `degrees` about z, for keys that state no
// angle: the matrix of 370 degrees is the matrix of 10.
std::string z_rotation_matrix(double degrees) {
  const double c = std::cos(degrees * pi / 180), s = std::sin(degrees * pi / 180);
  char text[256];
  std::snprintf(text, sizeof text, "[%.17g,%.17g,0,0, %.17g,%.17g,0,0, 0,0,1,0, 0,0,0,1]", c, -s, s, c);
  return text;
}

void expect_near(const Vec3& actual, const Vec3& expected, double tol = tolerance) {
  EXPECT_LT((actual - expected).norm(), tol)
      << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

void expect_same_parameters(const ProbeParameters& a, const ProbeParameters& b, double tol) {
  expect_near(a.omega, b.omega, tol);
  EXPECT_LT((a.log_stretch - b.log_stretch).norm(), tol);
  expect_near(a.displacement, b.displacement, tol);
  expect_near(a.centre, b.centre, tol);
}

// ---- Poses -------------------------------------------------------------------------------

// A stated 720 degrees is two whole turns: |ω| = 4π, although R = I.
TEST(EvaluateRig, StatedRotationKeepsItsBranch) {
  const Rig rig = parse(R"({"probes": [{"pose": {"rotate": {"axis": [0, 0, 1], "degrees": 720}}}]})");
  expect_near(omega_at(rig, 1), Vec3(0, 0, 4 * pi));
  // 350 degrees stated stays 350, where the principal log would say -10.
  const Rig rig350 = parse(R"({"probes": [{"pose": {"rotate": {"axis": [0, 0, 1], "degrees": 350}}}]})");
  expect_near(omega_at(rig350, 1), Vec3(0, 0, 350 * pi / 180));
}

// A matrix states no angle: 370 degrees as a matrix is the principal 10.
TEST(EvaluateRig, MatrixPoseTakesThePrincipalLog) {
  const Rig rig = parse(R"({"probes": [{"pose": {"matrix": )" + z_rotation_matrix(370) + "}}]}");
  expect_near(omega_at(rig, 1), Vec3(0, 0, 10 * pi / 180), 1e-12);
}

// The parameters compose back to the probe's transform A = M M0^-1: ψ and φ are inverse
// on the rig's branch, including beyond a half turn and with a tilted, scaled rest frame.
TEST(EvaluateRig, ParametersComposeToTheProbeTransform) {
  const Rig rig = parse(R"({"probes": [
      {"rest": {"position": [1, -2, 0.5], "axes": [[0, 2, 0], [-1, 0, 0], [0, 0.5, 3]]},
       "pose": {"scale": [1.5, 0.7, 2], "rotate": {"axis": [1, 2, 2], "degrees": 250},
                "translate": [0.3, 4, -1]}},
      {"rest": {"position": [3, 0, 0]},
       "pose": {"rotate": {"axis": [0, 1, 0], "degrees": -540}, "translate": [1, 1, 1]}},
      {"rest": {"position": [0, 0, 1], "axes": [[0, 2, 0], [-1, 0, 0], [0, 0, 3]]},
       "pose": {"scale": [1.5, 0.7, 2], "rotate": {"axis": [1, 2, 2], "degrees": 250}}}]})");
  const auto probes = evaluate_rig(rig, 1);
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const ProbeSpec& spec = rig.probes[i];
    const Mat4 expected = probe_transform(spec.rest, pose_frame(spec.rest, spec.pose));
    EXPECT_LT((compose(probes[i].parameters) - expected).norm(), tolerance) << spec.name;
    expect_near(probes[i].parameters.centre, translation_part(spec.rest));
  }
  // And the angles are the stated ones, not their principal values. (Only where the rest
  // axes are orthogonal: scaling along skewed axes is not a symmetric stretch, so its
  // polar rotation differs from the stated one, as probe 0 shows.)
  expect_near(probes[1].parameters.omega, Vec3(0, -3 * pi, 0));
  expect_near(probes[2].parameters.omega, Vec3(1, 2, 2).normalized() * (250 * pi / 180));
}

// The probe's own numbers travel with its parameters.
TEST(EvaluateRig, CarriesNamesAndRadii) {
  const Rig rig = parse(R"({"probes": [{"name": "a", "radius": 2, "strength": 0.5},
                                        {"constraint_radius": 0.25}]})");
  const auto probes = evaluate_rig(rig, 7);
  ASSERT_EQ(probes.size(), 2u);
  EXPECT_EQ(probes[0].name, "a");
  EXPECT_EQ(probes[0].radius, 2.0);
  EXPECT_EQ(probes[0].strength, 0.5);
  EXPECT_EQ(probes[0].constraint_radius, 1.0);
  EXPECT_EQ(probes[1].name, "probe1");
  EXPECT_EQ(probes[1].constraint_radius, 0.25);
}

// ---- Keys --------------------------------------------------------------------------------

// rig.md: a 720 degree turn keyed at two frames turns smoothly through both revolutions.
// In lie mode ω is the linear blend of the keys' ω, so frame 2 is exactly one turn
// (where R = I and the principal log would be 0) and frame 1.5 half a turn.
TEST(EvaluateRig, KeyedTurnPassesThroughEveryRevolution) {
  const Rig rig = parse(R"({"probes": [{"keys": [
      {"frame": 1, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 0}}},
      {"frame": 3, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 720}}}]}]})");
  expect_near(omega_at(rig, 1), Vec3::Zero());
  expect_near(omega_at(rig, 1.5), Vec3(0, 0, pi));
  expect_near(omega_at(rig, 2), Vec3(0, 0, 2 * pi));
  expect_near(omega_at(rig, 2.75), Vec3(0, 0, 3.5 * pi));
  expect_near(omega_at(rig, 3), Vec3(0, 0, 4 * pi));
}

// A key without a stated rotation takes the branch nearest the previous key's ω: after
// 350 degrees, the matrix of 370 (= 10) is 370, not 10 (which would spin back 340).
TEST(EvaluateRig, UnstatedKeyContinuesFromThePreviousKey) {
  const Rig rig = parse(R"({"probes": [{"keys": [
      {"frame": 1, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 350}}},
      {"frame": 2, "pose": {"matrix": )" +
                        z_rotation_matrix(370) + R"(}},
      {"frame": 3, "pose": {"matrix": )" +
                        z_rotation_matrix(400) + "}}]}]}");
  const auto keys = key_parameters(rig.probes[0]);
  ASSERT_EQ(keys.size(), 3u);
  expect_near(keys[1].omega, Vec3(0, 0, 370 * pi / 180), 1e-12);
  expect_near(keys[2].omega, Vec3(0, 0, 400 * pi / 180), 1e-12);  // and on from there
  expect_near(omega_at(rig, 2), Vec3(0, 0, 370 * pi / 180), 1e-12);
  expect_near(omega_at(rig, 1.5), Vec3(0, 0, 360 * pi / 180), 1e-12);
}

// The first key has no previous key: without a stated angle it takes the principal log.
TEST(EvaluateRig, FirstUnstatedKeyIsPrincipal) {
  const Rig rig = parse(R"({"probes": [{"keys": [
      {"frame": 1, "pose": {"matrix": )" +
                        z_rotation_matrix(370) + R"(}},
      {"frame": 2, "pose": {"matrix": )" +
                        z_rotation_matrix(380) + "}}]}]}");
  expect_near(omega_at(rig, 1), Vec3(0, 0, 10 * pi / 180), 1e-12);
  expect_near(omega_at(rig, 2), Vec3(0, 0, 20 * pi / 180), 1e-12);
}

// A key stating its angle resets the branch, whatever came before: 720 after 350 is 720.
TEST(EvaluateRig, StatedKeyOverridesContinuity) {
  const Rig rig = parse(R"({"probes": [{"keys": [
      {"frame": 1, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 350}}},
      {"frame": 2, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": -20}}}]}]})");
  expect_near(omega_at(rig, 2), Vec3(0, 0, -20 * pi / 180));
}

// Before the first key and after the last, the end key holds, bit for bit.
TEST(EvaluateRig, EndKeysHold) {
  const Rig rig = parse(R"({"probes": [{"keys": [
      {"frame": 10, "pose": {"translate": [1, 0, 0], "rotate": {"axis": [1, 0, 0], "degrees": 30}}},
      {"frame": 20, "pose": {"translate": [0, 5, 0], "scale": [2, 1, 1]}}]}]})");
  const auto keys = key_parameters(rig.probes[0]);
  for (const double frame : {-1e9, 0.0, 9.999, 10.0}) {
    const ProbeParameters p = evaluate_rig(rig, frame)[0].parameters;
    EXPECT_EQ(p.omega, keys[0].omega) << frame;
    EXPECT_EQ(p.displacement, keys[0].displacement) << frame;
    EXPECT_EQ(p.log_stretch, keys[0].log_stretch) << frame;
  }
  for (const double frame : {20.0, 20.001, 1e9}) {
    const ProbeParameters p = evaluate_rig(rig, frame)[0].parameters;
    EXPECT_EQ(p.omega, keys[1].omega) << frame;
    EXPECT_EQ(p.displacement, keys[1].displacement) << frame;
    EXPECT_EQ(p.log_stretch, keys[1].log_stretch) << frame;
  }
}

// In lie mode the blend of two keys is linear in (ω, Y, t) and ψ recovers them, so the
// parameters between keys are the keys' linear interpolation (at fractional frames too).
TEST(EvaluateRig, LieKeysInterpolateParametersLinearly) {
  const Rig rig = parse(R"({"probes": [{"rest": {"position": [1, 2, 3]}, "keys": [
      {"frame": 0, "pose": {"translate": [0, 0, 0], "scale": [1, 1, 1]}},
      {"frame": 4, "pose": {"translate": [10, -4, 2], "scale": [2, 0.5, 1.5],
                            "rotate": {"axis": [0, 1, 1], "degrees": 300}}}]}]})");
  const auto keys = key_parameters(rig.probes[0]);
  for (const double frame : {0.5, 1.0, 2.5, 3.9}) {
    const double u = frame / 4;
    ProbeParameters expected;
    expected.omega = (1 - u) * keys[0].omega + u * keys[1].omega;
    expected.log_stretch = (1 - u) * keys[0].log_stretch + u * keys[1].log_stretch;
    expected.displacement = (1 - u) * keys[0].displacement + u * keys[1].displacement;
    expected.centre = Vec3(1, 2, 3);
    expect_same_parameters(evaluate_rig(rig, frame)[0].parameters, expected, 1e-12);
  }
}

// Between two equal keys every blend mode holds the pose: each reproduces a probe blended
// with itself. Keys are hit exactly in every mode (no blend at a key frame).
TEST(EvaluateRig, EveryBlendModeHoldsEqualKeysAndHitsKeys) {
  const std::string pose = R"({"translate": [1, 2, 3], "scale": [1.2, 1, 0.8],
                                "rotate": {"axis": [1, 0, 0], "degrees": 40}})";
  for (const BlendMode mode : all_blend_modes()) {
    const std::string name(blend_mode_name(mode));
    const Rig rig = parse(R"({"blend": ")" + name + R"(", "probes": [{"rest": {"position": [0, 1, 0]},
        "keys": [{"frame": 1, "pose": )" +
                          pose + R"(}, {"frame": 2, "pose": )" + pose + R"(},
                 {"frame": 3, "pose": {"translate": [0, 0, 1]}}]}]})");
    const auto keys = key_parameters(rig.probes[0]);
    const ProbeSpec& spec = rig.probes[0];
    const Mat4 expected = probe_transform(spec.rest, pose_frame(spec.rest, spec.keys[0].pose));
    for (const double frame : {1.0, 1.25, 1.5, 2.0}) {
      EXPECT_LT((compose(evaluate_rig(rig, frame)[0].parameters) - expected).norm(), 1e-12)
          << name << " at frame " << frame;
    }
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const ProbeParameters p = evaluate_rig(rig, spec.keys[k].frame)[0].parameters;
      EXPECT_EQ(p.omega, keys[k].omega) << name;
      EXPECT_EQ(p.displacement, keys[k].displacement) << name;
    }
    // Between different keys the result is still a valid transform on the way.
    const ProbeParameters mid = evaluate_rig(rig, 2.5)[0].parameters;
    EXPECT_TRUE(compose(mid).allFinite()) << name;
  }
}

// No hidden state: a frame evaluated on its own equals the same frame evaluated after
// others (in any order), bit for bit, so frames can be farmed out to machines.
TEST(EvaluateRig, NoHiddenState) {
  const Rig rig = parse(R"({"probes": [
      {"keys": [{"frame": 1, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 350}}},
                {"frame": 5, "pose": {"matrix": )" +
                        z_rotation_matrix(370) + R"(}},
                {"frame": 9, "pose": {"matrix": )" +
                        z_rotation_matrix(200) + R"(}}]},
      {"pose": {"rotate": {"axis": [0, 1, 0], "degrees": 720}}}]})");
  const auto fresh = evaluate_rig(rig, 6.5);
  for (const double other : {9.0, 1.0, 3.0, 100.0, -4.0}) evaluate_rig(rig, other);
  const auto after = evaluate_rig(rig, 6.5);
  ASSERT_EQ(fresh.size(), after.size());
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    EXPECT_EQ(fresh[i].parameters.omega, after[i].parameters.omega);
    EXPECT_EQ(fresh[i].parameters.log_stretch, after[i].parameters.log_stretch);
    EXPECT_EQ(fresh[i].parameters.displacement, after[i].parameters.displacement);
  }
  // And the same rig parsed again (another process) agrees too.
  const Rig again = parse(R"({"probes": [
      {"keys": [{"frame": 9, "pose": {"matrix": )" +
                          z_rotation_matrix(200) + R"(}},
                {"frame": 1, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 350}}},
                {"frame": 5, "pose": {"matrix": )" +
                          z_rotation_matrix(370) + R"(}}]},
      {"pose": {"rotate": {"axis": [0, 1, 0], "degrees": 720}}}]})");
  EXPECT_EQ(evaluate_rig(again, 6.5)[0].parameters.omega, fresh[0].parameters.omega);
  // The 200-degree key continues from 370: 200 is 170 away, 560 is 190 away.
  expect_near(key_parameters(rig.probes[0])[2].omega, Vec3(0, 0, 200 * pi / 180), 1e-12);
}

// A frame must be a number: NaN would fall between no keys.
TEST(EvaluateRig, NonFiniteFrameIsAnError) {
  const Rig rig = parse(R"({"probes": [{}]})");
  EXPECT_THROW(evaluate_rig(rig, std::numeric_limits<double>::quiet_NaN()), InputError);
  EXPECT_THROW(evaluate_rig(rig, std::numeric_limits<double>::infinity()), InputError);
}

// A blend that cannot represent a key (log3 has no real log of a half turn) is an
// InputError naming the probe, raised where the keys are blended.
TEST(EvaluateRig, UnrepresentableKeyNamesTheProbe) {
  const Rig rig = parse(R"({"blend": "log3", "probes": [{"name": "spin", "keys": [
      {"frame": 1, "pose": {}},
      {"frame": 2, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 180}}}]}]})");
  try {
    evaluate_rig(rig, 1.5);
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'spin'"), std::string::npos) << error.what();
  }
}

// The linear blend of 0 and 180 degrees is flat halfway (candy wrapper: Â = diag(0, 0, 1)
// up to the rounding of sin π): no probe has that transform, so evaluating there is an
// error naming the probe, its keys and the frame, while a quarter of the way (a squashed
// but proper frame) is fine.
TEST(EvaluateRig, LinearBlendThroughASingularTransformIsAnError) {
  const Rig rig = parse(R"({"blend": "linear", "probes": [{"name": "flat", "keys": [
      {"frame": 1, "pose": {}},
      {"frame": 3, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 180}}}]}]})");
  try {
    evaluate_rig(rig, 2);
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()),
              "probe 'flat': between its keys at frames 1 and 3, the linear blend cannot pose "
              "it at frame 2 (probe transform ill-conditioned, its stretches differ by more "
              "than 1e12); use another blend");
  }
  const Mat4 quarter = compose(evaluate_rig(rig, 1.5)[0].parameters);
  EXPECT_LT((linear_part(quarter) - Vec3(0.5, 0.5, 1).asDiagonal().toDenseMatrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace probedeform
