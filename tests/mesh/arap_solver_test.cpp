// The as-rigid-as-possible solve (src/mesh/arap_solver.cpp) and the mesh deformer around
// it (src/mesh/mesh_deformer.cpp): exact reproduction of one probe, rigid invariance,
// monotone refinement, anchors, refactoring, and broken meshes.
#include "mesh/arap_solver.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "mesh/mesh_deformer.hpp"
#include "mesh/mesh_test_support.hpp"
#include "rig/rig.hpp"
#include "support/random_rig.hpp"
#include "util/error.hpp"

namespace probedeform::mesh {
namespace {

using probedeform::testing::RandomGeometry;

ProbeSpec probe_at(const Mat4& rest, const Mat4& pose, double constraint_radius) {
  ProbeSpec probe;
  probe.name = "p";
  probe.rest = rest;
  probe.pose.matrix = pose;
  probe.radius = 2.0 * constraint_radius;
  probe.constraint_radius = constraint_radius;
  return probe;
}

Rig rig_of(std::vector<ProbeSpec> probes) {
  Rig rig;
  for (std::size_t i = 0; i < probes.size(); ++i) probes[i].name = "p" + std::to_string(i);
  rig.probes = std::move(probes);
  return rig;
}

// Settings for `iterations` solves, with the energies reported.
MeshDeformSettings solve_settings(int iterations) {
  MeshDeformSettings settings;
  settings.iterations = iterations;
  settings.report_energies = true;
  return settings;
}

MeshFrame deform_mesh(const TriangleMesh& mesh, const Rig& rig, MeshDeformSettings settings = {}) {
  MeshDeformer deformer(mesh, rig, {}, std::move(settings));
  MeshFrame out;
  deformer.deform(make_mesh_deform_frame(rig, 1.0), out);
  return out;
}

// One probe: every face's target is the probe's linear part and A v satisfies every
// constraint, so the energy's minimum is 0 at x' = A x exactly, shear included.
TEST(ArapSolver, OneProbeReproducesAnyAffineMapOnTheWholeMesh) {
  RandomGeometry random(7);
  const TriangleMesh sphere = testing::icosphere(2);
  for (int trial = 0; trial < 5; ++trial) {
    Mat3 shear = Mat3::Identity();
    shear(0, 1) = random.uniform(-0.8, 0.8);
    shear(2, 0) = random.uniform(-0.5, 0.5);
    const Mat4 a = make_affine(random.rotation() * random.stretch(0.5, 2.0) * shear, random.vector(3.0));
    const Mat4 rest = make_affine(Mat3::Identity(), Vec3(0.3, -0.2, 0.9));
    const Rig rig = rig_of({probe_at(rest, a * rest, 0.8)});
    for (int iterations : {1, 4}) {
      const MeshFrame out = deform_mesh(sphere, rig, solve_settings(iterations));
      for (std::size_t v = 0; v < sphere.vertices.size(); ++v) {
        const Vec3 expected = linear_part(a) * sphere.vertices[v] + translation_part(a);
        EXPECT_LT((out.positions[v] - expected).norm(), 1e-9) << "trial " << trial << " vertex " << v;
      }
      for (double e : out.energies) EXPECT_LT(e, 1e-16);
    }
  }
}

// Deforming G x with every probe moved by the same rigid G: the whole mesh moves by G.
TEST(ArapSolver, AllProbesMovedByOneRigidMotionMoveTheMeshRigidly) {
  RandomGeometry random(11);
  TriangleMesh mesh = testing::grid_mesh(12, 8, 3.0);
  for (Vec3& v : mesh.vertices) v.z() = 0.3 * std::sin(v.x()) * std::cos(v.y());  // not flat
  for (int trial = 0; trial < 4; ++trial) {
    const Mat4 g = random.rigid_motion();
    std::vector<ProbeSpec> probes;
    for (const Vec3& c : {Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(1.5, 3, 0)}) {
      const Mat4 rest = make_affine(random.rotation(), c);
      probes.push_back(probe_at(rest, g * rest, 0.9));
    }
    const Rig rig = rig_of(probes);
    const MeshFrame out = deform_mesh(mesh, rig, solve_settings(3));
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      const Vec3 expected = linear_part(g) * mesh.vertices[v] + translation_part(g);
      EXPECT_LT((out.positions[v] - expected).norm(), 1e-9) << "trial " << trial << " vertex " << v;
      EXPECT_LT((out.vertex_linear[v] - linear_part(g)).norm(), 1e-9);
    }
  }
}

// A plate bent by a probe turning one end: each refinement takes the rotation of the
// last solution, which is the nearest rotation to it, so the energy cannot rise.
TEST(ArapSolver, TheEnergyNeverRisesFromOneIterationToTheNext) {
  const TriangleMesh plate = testing::grid_mesh(24, 6, 4.0);
  for (double degrees : {45.0, 120.0, 300.0}) {
    ProbeSpec fixed =
        probe_at(make_affine(Mat3::Identity(), Vec3(0, 0.5, 0)), make_affine(Mat3::Identity(), Vec3(0, 0.5, 0)), 0.8);
    ProbeSpec turning;
    turning.rest = make_affine(Mat3::Identity(), Vec3(4, 0.5, 0));
    turning.pose.rotate = AxisAngle{Vec3::UnitY(), degrees};
    turning.pose.scale = Vec3(1.3, 1.3, 1.3);
    turning.radius = 1.6;
    turning.constraint_radius = 0.8;
    const Rig rig = rig_of({fixed, turning});
    const MeshFrame out = deform_mesh(plate, rig, solve_settings(8));
    ASSERT_EQ(out.energies.size(), 8u);
    for (std::size_t k = 1; k < out.energies.size(); ++k) {
      EXPECT_LE(out.energies[k], out.energies[k - 1] * (1 + 1e-12)) << degrees << "°, iteration " << k + 1;
    }
    EXPECT_LT(out.energies.back(), out.energies.front()) << "the refinement did something";
  }
}

// The same on seeded random rigs: three probes each turned by up to 2.5 rad and
// stretched (eigenvalues 0.7 to 1.4), ten iterations.
TEST(ArapSolver, TheEnergyNeverRisesOnRandomRigs) {
  RandomGeometry random(5);
  const TriangleMesh sphere = testing::icosphere(3);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<ProbeSpec> probes;
    for (int i = 0; i < 3; ++i) {
      const Mat4 rest = make_affine(random.rotation(), random.unit_vector());
      probes.push_back(probe_at(rest, random.pose_of(rest, 2.5), 0.5));
    }
    const MeshFrame out = deform_mesh(sphere, rig_of(probes), solve_settings(10));
    for (std::size_t k = 1; k < out.energies.size(); ++k) {
      EXPECT_LE(out.energies[k], out.energies[k - 1] * (1 + 1e-12)) << "trial " << trial << ", iteration " << k + 1;
    }
  }
}

// A mesh out of every probe's constraint radius: each probe holds its nearest vertex, so
// the translation is fixed (one probe still reproduces its map exactly).
TEST(ArapSolver, AMeshNoConstraintReachesIsAnchoredAtTheNearestVertices) {
  const TriangleMesh sphere = testing::icosphere(1);
  const Mat4 rest = make_affine(Mat3::Identity(), Vec3(5, 0, 0));
  const Mat4 a = make_affine(Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix(), Vec3(1, 2, 3));
  const Rig rig = rig_of({probe_at(rest, a * rest, 0.5)});
  ArapSolver solver(sphere, {{}, constraint_probes(rig), 1.0});
  EXPECT_EQ(solver.nearest_vertex_anchors(), 1u);
  const MeshFrame out = deform_mesh(sphere, rig);
  for (std::size_t v = 0; v < sphere.vertices.size(); ++v) {
    EXPECT_LT((out.positions[v] - (linear_part(a) * sphere.vertices[v] + translation_part(a))).norm(), 1e-9);
  }
}

// H depends on the rest mesh and the constraints only: frames reuse the factor; a new
// constraint radius or centre refactors.
TEST(ArapSolver, FramesReuseTheFactorAndNewConstraintsRefactor) {
  const TriangleMesh plate = testing::grid_mesh(6, 6, 1.0);
  std::vector<ConstraintProbe> probes = {{Vec3(0, 0, 0), 0.4}, {Vec3(1, 1, 0), 0.4}};
  ArapSolver solver(plate, {{}, probes, 1.0});
  std::vector<Mat3> targets(plate.triangles.size(), Mat3::Identity());
  std::vector<Affine> maps(2);
  std::vector<Vec3> out(plate.vertices.size());
  for (int frame = 0; frame < 3; ++frame) {
    maps[1].offset = Vec3(0.1 * frame, 0, 0);
    solver.solve(targets, maps, 2, out);
  }
  EXPECT_EQ(solver.factor_count(), 1u);
  EXPECT_FALSE(solver.update_probes(probes));
  probes[1].radius = 0.6;
  EXPECT_TRUE(solver.update_probes(probes));
  probes[0].centre.x() = 0.1;
  EXPECT_TRUE(solver.update_probes(probes));
  EXPECT_EQ(solver.factor_count(), 3u);
  // The refactor keeps the first factor's ordering and analysis: it solves as a solver
  // built for these probes does.
  solver.solve(targets, maps, 2, out);
  ArapSolver fresh(plate, {{}, probes, 1.0});
  std::vector<Vec3> expected(plate.vertices.size());
  fresh.solve(targets, maps, 2, expected);
  for (std::size_t v = 0; v < out.size(); ++v) EXPECT_LT((out[v] - expected[v]).norm(), 1e-10) << "vertex " << v;
}

// A sphere and a plate glued together badly: planted zero-area faces (a repeated index, a
// collinear triple), a seam of duplicated vertices, a vertex in no face, a fin on one
// edge and a second component beyond every probe. The output is finite, the seam stays
// closed, and everything is counted.
TEST(ArapSolver, BrokenMeshesGiveFiniteOutputAndCountTheirDefects) {
  TriangleMesh mesh = testing::grid_mesh(4, 4, 1.0);  // 25 vertices, 32 triangles
  const auto n = static_cast<std::uint32_t>(mesh.vertices.size());
  // Duplicate the column x = 0.5 (i = 2) for the triangles left of it: a seam.
  std::vector<std::uint32_t> copy_of(n, UINT32_MAX);
  for (std::uint32_t j = 0; j <= 4; ++j) {
    copy_of[j * 5 + 2] = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back(mesh.vertices[j * 5 + 2]);
  }
  for (Triangle& t : mesh.triangles) {
    const bool left = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]).x() / 3 < 0.5;
    if (!left) continue;
    for (auto& v : t) {
      if (copy_of[v] != UINT32_MAX) v = copy_of[v];
    }
  }
  mesh.triangles.push_back({0, 0, 1});  // repeated index
  mesh.vertices.push_back({2, 0, 0});
  mesh.triangles.push_back({0, 1, static_cast<std::uint32_t>(mesh.vertices.size() - 1)});  // collinear
  mesh.vertices.push_back({0.5, 0.5, 1});
  mesh.triangles.push_back({6, 7, static_cast<std::uint32_t>(mesh.vertices.size() - 1)});  // a fin on 6-7
  mesh.vertices.push_back({9, 9, 9});                                                      // in no face
  const auto far = static_cast<std::uint32_t>(mesh.vertices.size());
  for (const Vec3& v : {Vec3(20, 0, 0), Vec3(21, 0, 0), Vec3(20, 1, 0)}) mesh.vertices.push_back(v);
  mesh.triangles.push_back({far, far + 1, far + 2});  // a component of its own

  const Mat4 rest = make_affine(Mat3::Identity(), Vec3(0, 0, 0));
  const Mat4 turn = make_affine(Eigen::AngleAxisd(1.0, Vec3::UnitX()).toRotationMatrix(), Vec3(0, 0.2, 0));
  const Mat4 rest2 = make_affine(Mat3::Identity(), Vec3(1, 1, 0));
  const Rig rig = rig_of({probe_at(rest, turn * rest, 0.4), probe_at(rest2, rest2, 0.4)});
  MeshDeformer deformer(mesh, rig, {}, solve_settings(3));
  const MeshRepair& repair = deformer.repair();
  EXPECT_EQ(repair.degenerate_triangles, 2u);
  EXPECT_EQ(repair.duplicate_vertices, 5u);
  EXPECT_EQ(repair.unreferenced_vertices, 2u);  // (2, 0, 0) is only in the collinear face; (9, 9, 9)
  EXPECT_EQ(repair.non_manifold_edges, 1u);
  EXPECT_EQ(repair.components, 2u);
  EXPECT_EQ(deformer.solver()->anchored_components(), 1u);
  EXPECT_NE(repair.summary().find("2 degenerate faces left out"), std::string::npos) << repair.summary();
  MeshFrame out;
  deformer.deform(make_mesh_deform_frame(rig, 1.0), out);
  for (const Vec3& p : out.positions) EXPECT_TRUE(p.allFinite());
  for (const Mat3& j : out.vertex_linear) EXPECT_TRUE(j.allFinite());
  for (std::uint32_t j = 0; j <= 4; ++j) {
    EXPECT_EQ(out.positions[j * 5 + 2], out.positions[copy_of[j * 5 + 2]]) << "the seam opened at row " << j;
  }
  EXPECT_GT((out.positions[0] - mesh.vertices[0]).norm(), 0.01) << "the probe moved the plate";
}

TEST(ArapSolver, RefusesStiffnessOfTheWrongLengthOrSign) {
  const TriangleMesh plate = testing::grid_mesh(2, 2, 1.0);
  const std::vector<ConstraintProbe> probes = {{Vec3::Zero(), 0.5}};
  EXPECT_THROW(ArapSolver(plate, {std::vector<double>(3, 1.0), probes, 1.0}), InputError);
  std::vector<double> negative(plate.triangles.size(), 1.0);
  negative[2] = -1.0;
  EXPECT_THROW(ArapSolver(plate, {negative, probes, 1.0}), InputError);
  EXPECT_THROW(ArapSolver(plate, {{}, probes, 0.0}), InputError);
}

// The cut-off of math.md: 1 at the centre, 0 from the radius on, ((r - C) / C)² between.
TEST(ArapSolver, ConstraintFalloffIsTheCutOffOfMathMd) {
  const ConstraintProbe probe{Vec3(1, 0, 0), 2.0};
  EXPECT_DOUBLE_EQ(constraint_falloff(probe, Vec3(1, 0, 0)), 1.0);
  EXPECT_DOUBLE_EQ(constraint_falloff(probe, Vec3(2, 0, 0)), 0.25);  // ((1 - 2) / 2)²
  EXPECT_EQ(constraint_falloff(probe, Vec3(3, 0, 0)), 0.0);
  EXPECT_EQ(constraint_falloff(probe, Vec3(1, 5, 0)), 0.0);
}

}  // namespace
}  // namespace probedeform::mesh
