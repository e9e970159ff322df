// The facade's rigs and points made in memory (src/api/in_memory.cpp), through the public
// header only: what a program that edits a rig deforms.
#include <gtest/gtest.h>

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

}  // namespace
