// What the solve makes of broken meshes (src/mesh/mesh_repair.cpp): tiny literal cases,
// each with the count it must give and why.
#include "mesh/mesh_repair.hpp"

#include <gtest/gtest.h>

#include "mesh/mesh_test_support.hpp"

namespace probedeform::mesh {
namespace {

// A clean grid: nothing to report, the welded mesh is the mesh.
TEST(MeshRepair, ACleanMeshComesThroughUnchanged) {
  const TriangleMesh grid = testing::grid_mesh(3, 2, 1.0);
  const MeshRepair repair = repair_mesh(grid);
  EXPECT_FALSE(repair.has_defects());
  EXPECT_EQ(repair.summary(), "");
  EXPECT_EQ(repair.welded.vertices, grid.vertices);
  EXPECT_EQ(repair.welded.triangles, grid.triangles);
  EXPECT_EQ(repair.components, 1u);
}

// Two triangles of a square that do not share vertex objects, only positions: welded into
// one component of 4 vertices.
TEST(MeshRepair, VerticesAtTheSamePositionAreWelded) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}, {3, 4, 5}};
  const MeshRepair repair = repair_mesh(mesh);
  EXPECT_EQ(repair.duplicate_vertices, 2u);
  EXPECT_EQ(repair.welded.vertices.size(), 4u);
  EXPECT_EQ(repair.welded_index[3], repair.welded_index[0]);
  EXPECT_EQ(repair.welded_index[4], repair.welded_index[2]);
  EXPECT_EQ(repair.components, 1u);
  // -0 and +0 are one position.
  mesh.vertices[3] = {-0.0, 0, -0.0};
  EXPECT_EQ(repair_mesh(mesh).duplicate_vertices, 2u);
}

// Zero area three ways: a repeated index, three collinear points, and a sliver whose
// area is below 1e-12 of its longest edge squared. A triangle of two welded corners is
// one too.
TEST(MeshRepair, DegenerateTrianglesAreLeftOut) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {0.5, 1e-13, 0}, {1, 0, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 0, 1}, {0, 1, 3}, {0, 3, 4}, {0, 1, 5}};
  const MeshRepair repair = repair_mesh(mesh);
  EXPECT_EQ(repair.degenerate_triangles, 4u);
  ASSERT_EQ(repair.welded.triangles.size(), 1u);
  EXPECT_EQ(repair.source_triangle[0], 0u);
  // (2, 0, 0) and (0.5, 1e-13, 0) are only in left-out triangles.
  EXPECT_EQ(repair.unreferenced_vertices, 2u);
  EXPECT_EQ(repair.welded_index[3], kNotSolved);
  EXPECT_EQ(repair.welded_index[4], kNotSolved);
  EXPECT_NE(repair.summary().find("4 degenerate faces left out"), std::string::npos) << repair.summary();
}

// Three triangles on one edge (a fin), and a second, separate triangle.
TEST(MeshRepair, NonManifoldEdgesAndComponentsAreCounted) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {5, 5, 5}, {6, 5, 5}, {5, 6, 5}};
  mesh.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {5, 6, 7}};
  const MeshRepair repair = repair_mesh(mesh);
  EXPECT_EQ(repair.non_manifold_edges, 1u);
  EXPECT_EQ(repair.components, 2u);
  EXPECT_EQ(repair.component[repair.welded_index[0]], repair.component[repair.welded_index[4]]);
  EXPECT_NE(repair.component[repair.welded_index[0]], repair.component[repair.welded_index[5]]);
  EXPECT_EQ(repair.summary(), "1 non-manifold edge, 2 components");
}

// NaN positions do not reach the solve.
TEST(MeshRepair, NonFinitePositionsMakeTheirTrianglesDegenerate) {
  TriangleMesh mesh = testing::grid_mesh(1, 1, 1.0);
  mesh.vertices[3].x() = std::nan("");
  const MeshRepair repair = repair_mesh(mesh);
  EXPECT_EQ(repair.degenerate_triangles, 2u);  // vertex 3 is in both triangles of the cell
  EXPECT_TRUE(repair.welded.triangles.empty());
}

}  // namespace
}  // namespace probedeform::mesh
