// The facade's rigs and points made in memory (src/api/in_memory.cpp), through the public
// header only: what a program that edits a rig deforms.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "probedeform/probedeform.hpp"

namespace pd = probedeform::api;

namespace {

// One probe at the origin turned 90 degrees about z: (1, 0, 0) goes to (0, 1, 0), the
// probe's only weight being 1 after the linear normalisation.
const char* const kQuarterTurn = R"({"version": 1, "probes": [
  {"name": "p", "rest": {"position": [0, 0, 0]}, "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 90}}}]})";

TEST(InMemory, ARigFromTextDeformsPointsFromPositions) {
  const pd::Rig rig = pd::parse_rig(kQuarterTurn, "edited rig");
  EXPECT_EQ(rig.probe_count(), 1u);
  EXPECT_EQ(rig.path(), "edited rig");
  pd::Points points = pd::make_points({1, 0, 0, 0, 0, 2}, "preview");
  ASSERT_EQ(points.point_count(), 2u);
  pd::DeformerOptions options;
  options.backend = "cpu";
  pd::Deformer(rig, options).deform(points, 1.0);
  const std::vector<double> out = points.positions();
  EXPECT_NEAR(out[0], 0.0, 1e-12);
  EXPECT_NEAR(out[1], 1.0, 1e-12);
  EXPECT_NEAR(out[5], 2.0, 1e-12);  // on the axis: unmoved
}

TEST(InMemory, BadTextAndPositionsAreInputErrorsNamingTheirSource) {
  try {
    (void)pd::parse_rig(R"({"version": 1, "probes": [{"radius": "big"}]})", "edited rig");
    FAIL() << "a string radius was accepted";
  } catch (const probedeform::InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind("edited rig: probes[0].radius", 0), 0u) << error.what();
  }
  EXPECT_THROW((void)pd::make_points({1, 2, 3, 4}, "preview"), probedeform::InputError);
}

// What an editor's preview runs: positions alone into its own buffer, the rig swapped on the
// same Deformer. The same bits as deform on the same backend; the mask scales the weights.
TEST(InMemory, PositionsAloneAreWhatDeformWritesAndTheRigCanChange) {
  const std::vector<double> rest = {1, 0, 0, 0.5, 0.25, 1, -0.75, 0.5, 2};
  pd::DeformerOptions options;
  options.backend = "simd";
  pd::Deformer deformer(pd::parse_rig(kQuarterTurn, "edited rig"), options);
  pd::Points points = pd::make_points(rest, "preview");
  deformer.deform(points, 1.0);
  std::vector<double> deformed(rest.size());
  deformer.deform_positions(rest, {}, 1.0, deformed);
  EXPECT_EQ(deformed, points.positions());  // bit for bit
  // A mask of 0 leaves its point where it is (no weight, the identity's), 1 turns it.
  deformer.deform_positions(rest, std::vector<double>{0, 1, 1}, 1.0, deformed);
  EXPECT_NEAR(deformed[0], 1.0, 1e-6);
  EXPECT_NEAR(deformed[1], 0.0, 1e-6);
  EXPECT_NEAR(deformed[3], -0.25, 1e-6);
  EXPECT_NEAR(deformed[4], 0.5, 1e-6);
  // Another rig on the same deformer: half a turn sends (1, 0, 0) to (-1, 0, 0).
  std::string half_turn = kQuarterTurn;
  half_turn.replace(half_turn.find("90"), 2, "180");
  deformer.set_rig(pd::parse_rig(half_turn, "edited rig"));
  deformer.deform_positions(rest, {}, 1.0, deformed);
  EXPECT_NEAR(deformed[0], -1.0, 1e-6);
  EXPECT_NEAR(deformed[1], 0.0, 1e-6);
  // Sizes that do not match are refused.
  std::vector<double> too_few(3);
  EXPECT_THROW(deformer.deform_positions(rest, {}, 1.0, too_few), probedeform::InputError);
  EXPECT_THROW(deformer.deform_positions(rest, std::vector<double>{1}, 1.0, deformed), probedeform::InputError);
}

TEST(InMemory, TheMaskAttributeIsWhatTheRigsWeightsName) {
  EXPECT_EQ(pd::parse_rig(kQuarterTurn, "edited rig").mask_attribute(), std::nullopt);
  std::string masked = kQuarterTurn;
  masked.replace(masked.find(R"("probes")"), 0, R"("weights": {"mask": "m"}, )");
  EXPECT_EQ(pd::parse_rig(masked, "edited rig").mask_attribute(), std::optional<std::string>("m"));
}

}  // namespace
