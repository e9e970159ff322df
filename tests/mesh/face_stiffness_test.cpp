// Face stiffness (src/mesh/face_stiffness.cpp): painted per vertex, learnt from examples.
#include "mesh/face_stiffness.hpp"

#include <gtest/gtest.h>

#include "mesh/mesh_test_support.hpp"
#include "support/random_rig.hpp"
#include "util/error.hpp"

namespace probedeform::mesh {
namespace {

TEST(FaceStiffness, PerVertexValuesAverageOverEachTriangle) {
  const TriangleMesh grid = testing::grid_mesh(1, 1, 1.0);  // triangles {0,1,3} and {0,3,2}
  const std::vector<double> values = {0.0, 3.0, 6.0, 9.0};
  EXPECT_EQ(stiffness_from_vertices(grid, values), (std::vector<double>{4.0, 5.0}));
}

// The Hencky strain is rotation invariant: a rigid motion strains nothing, and a uniform
// scale by s strains every face by |log s| sqrt(3) (the ghost scales with sqrt(area) = s).
TEST(FaceStiffness, StrainIsZeroForRigidMotionsAndLogScaleForAScale) {
  probedeform::testing::RandomGeometry random(3);
  const TriangleMesh sphere = testing::icosphere(1);
  const Mat4 g = random.rigid_motion();
  std::vector<Vec3> moved, scaled;
  for (const Vec3& v : sphere.vertices) {
    moved.push_back(linear_part(g) * v + translation_part(g));
    scaled.push_back(2.0 * v);
  }
  for (double s : face_strain(sphere, moved)) EXPECT_NEAR(s, 0.0, 1e-12);
  for (double s : face_strain(sphere, scaled)) EXPECT_NEAR(s, std::log(2.0) * std::sqrt(3.0), 1e-12);
}

// A plate whose right half is stretched along x in the example: those faces become soft,
// the left half keeps 1.
TEST(FaceStiffness, FacesThatStretchInTheExamplesBecomeSoft) {
  const TriangleMesh plate = testing::grid_mesh(8, 2, 1.0);
  std::vector<Vec3> example;
  for (const Vec3& v : plate.vertices)
    example.emplace_back(v.x() <= 0.5 ? v.x() : 0.5 + 2.0 * (v.x() - 0.5), v.y(), v.z());
  const std::vector<std::vector<Vec3>> examples = {plate.vertices, example};
  const std::vector<double> stiffness = learn_stiffness(plate, examples);
  for (std::size_t f = 0; f < plate.triangles.size(); ++f) {
    const bool right = centroid(plate, plate.triangles[f]).x() > 0.5;
    if (right) {
      // Half of the faces stretch by the same amount, so s_τ = 2 s̄ and α = 1/3.
      EXPECT_NEAR(stiffness[f], 1.0 / 3.0, 1e-12) << f;
    } else {
      EXPECT_EQ(stiffness[f], 1.0) << f;
    }
  }
  // No example that stretches: every face stays 1.
  for (double s : learn_stiffness(plate, std::vector<std::vector<Vec3>>{plate.vertices})) EXPECT_EQ(s, 1.0);
}

TEST(FaceStiffness, AnExampleWithAnotherVertexCountIsAnError) {
  const TriangleMesh plate = testing::grid_mesh(2, 2, 1.0);
  const std::vector<std::vector<Vec3>> examples = {plate.vertices, {Vec3::Zero()}};
  try {
    learn_stiffness(plate, examples);
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("example 2"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace probedeform::mesh
