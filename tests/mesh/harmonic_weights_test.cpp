#include "mesh/harmonic_weights.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "mesh/cotangent_laplacian.hpp"
#include "mesh/mesh_test_support.hpp"
#include "support/random_rig.hpp"
#include "util/error.hpp"

namespace probedeform::mesh {
namespace {

using probedeform::testing::RandomGeometry;
using testing::grid_mesh;
using testing::icosphere;

// Every weight a number in [0, 1], every vertex's weights summing to 1.
void expect_partition_of_unity(const HarmonicWeights& w, std::size_t vertex_count) {
  ASSERT_EQ(w.weights.size(), vertex_count * w.probe_count);
  for (std::size_t v = 0; v < vertex_count; ++v) {
    double sum = 0.0;
    for (const double x : w.at(v)) {
      ASSERT_TRUE(std::isfinite(x)) << "vertex " << v;
      EXPECT_GE(x, 0.0) << "vertex " << v;
      EXPECT_LE(x, 1.0) << "vertex " << v;
      sum += x;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12) << "vertex " << v;
  }
}

// The held vertex nearest `x`, found the obvious way.
std::size_t nearest_vertex(const TriangleMesh& mesh, const Vec3& x) {
  std::size_t best = 0;
  for (std::size_t v = 1; v < mesh.vertices.size(); ++v) {
    if ((mesh.vertices[v] - x).squaredNorm() < (mesh.vertices[best] - x).squaredNorm()) best = v;
  }
  return best;
}

// Probes just above given vertices: their anchors are those vertices.
std::vector<Vec3> probes_above(const TriangleMesh& mesh, std::initializer_list<std::size_t> vertices) {
  std::vector<Vec3> centres;
  for (const std::size_t v : vertices) centres.push_back(mesh.vertices[v] + Vec3(0.01, -0.005, 0.1));
  return centres;
}

TriangleMesh jittered_grid(int n, unsigned seed) {
  TriangleMesh mesh = grid_mesh(n, n, 1.0);
  RandomGeometry random(seed);
  const double jitter = 0.2 / n;
  for (Vec3& v : mesh.vertices) v += Vec3(random.uniform(-jitter, jitter), random.uniform(-jitter, jitter), 0.0);
  return mesh;
}

// `b` appended to `a`, its indices shifted.
TriangleMesh disjoint_union(TriangleMesh a, const TriangleMesh& b) {
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Triangle& t : b.triangles) a.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return a;
}

TriangleMesh translated(TriangleMesh mesh, const Vec3& by) {
  for (Vec3& v : mesh.vertices) v += by;
  return mesh;
}

// The clamped cotangent Laplacian built again, densely, from the angles themselves
// (acos and tan, not the library's dot/cross), for an independent reference.
Eigen::MatrixXd dense_clamped_laplacian(const TriangleMesh& mesh) {
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  Eigen::MatrixXd weight = Eigen::MatrixXd::Zero(n, n);
  for (const Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Vec3& a = mesh.vertices[t[k]];
      const Vec3 u = (mesh.vertices[t[(k + 1) % 3]] - a).normalized();
      const Vec3 w = (mesh.vertices[t[(k + 2) % 3]] - a).normalized();
      const double cot = 1.0 / std::tan(std::acos(u.dot(w)));
      weight(t[(k + 1) % 3], t[(k + 2) % 3]) += cot / 2;
      weight(t[(k + 2) % 3], t[(k + 1) % 3]) += cot / 2;
    }
  }
  weight = weight.cwiseMax(0.0);
  Eigen::MatrixXd laplacian = -weight;
  laplacian.diagonal() = weight.rowwise().sum();
  return laplacian;
}

// Anchors carry their boundary values exactly, and the weights are a partition of unity
// in [0, 1] (the clamped Laplacian's maximum principle). Between the anchors each field
// is harmonic: (L w_i)_v = 0 at every free vertex.
TEST(HarmonicWeights, ExactAtAnchorsHarmonicBetween) {
  const TriangleMesh mesh = jittered_grid(12, 1);
  const std::vector<std::size_t> anchors = {0, 40, 100, 168};
  const std::vector<Vec3> centres = probes_above(mesh, {0, 40, 100, 168});
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  ASSERT_EQ(w.probe_count, 4u);
  expect_partition_of_unity(w, mesh.vertices.size());
  for (std::size_t a = 0; a < anchors.size(); ++a) {
    ASSERT_EQ(nearest_vertex(mesh, centres[a]), anchors[a]);
    for (std::size_t i = 0; i < anchors.size(); ++i) {
      EXPECT_EQ(w.at(anchors[a])[i], i == a ? 1.0 : 0.0) << "anchor " << a << " probe " << i;
    }
  }
  EXPECT_EQ(w.shared_anchor_vertices, 0u);
  EXPECT_EQ(w.unanchored_components, 0u);
  EXPECT_EQ(w.isolated_vertices, 0u);

  const SparseMatrix laplacian = cotangent_laplacian(mesh, {.clamp_negative_weights = true});
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  for (std::size_t i = 0; i < w.probe_count; ++i) {
    Eigen::VectorXd field(n);
    for (Eigen::Index v = 0; v < n; ++v) field[v] = w.at(static_cast<std::size_t>(v))[i];
    const Eigen::VectorXd residual = laplacian * field;
    for (Eigen::Index v = 0; v < n; ++v) {
      if (std::find(anchors.begin(), anchors.end(), static_cast<std::size_t>(v)) != anchors.end()) continue;
      EXPECT_NEAR(residual[v], 0.0, 1e-12) << "probe " << i << " vertex " << v;
      // The strong maximum principle: the free vertices are connected and see both a 1
      // and a 0, so no free weight reaches either.
      EXPECT_GT(field[v], 0.0) << "probe " << i << " vertex " << v;
      EXPECT_LT(field[v], 1.0) << "probe " << i << " vertex " << v;
    }
  }
}

// The same weights as a dense solve of the reduced system L_ff W_f = -L_fc W_c, with L
// rebuilt from the angles and factored by full-pivot LU.
TEST(HarmonicWeights, MatchesADenseSolveOfTheReducedSystem) {
  const TriangleMesh mesh = jittered_grid(6, 2);
  // The jitter pushes some diagonals' opposite angles past 180°: the clamp matters here.
  ASSERT_GT(SparseMatrix(cotangent_laplacian(mesh)).coeffs().maxCoeff(), 0.0);
  const std::vector<std::size_t> anchors = {3, 21, 45};
  const std::vector<Vec3> centres = probes_above(mesh, {3, 21, 45});
  const HarmonicWeights w = harmonic_weights(mesh, centres);

  const Eigen::MatrixXd laplacian = dense_clamped_laplacian(mesh);
  const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
  std::vector<Eigen::Index> free;
  for (Eigen::Index v = 0; v < n; ++v) {
    if (std::find(anchors.begin(), anchors.end(), static_cast<std::size_t>(v)) == anchors.end()) free.push_back(v);
  }
  const auto nf = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd lff(nf, nf), rhs(nf, 3);
  for (Eigen::Index r = 0; r < nf; ++r) {
    for (Eigen::Index c = 0; c < nf; ++c) lff(r, c) = laplacian(free[r], free[c]);
    for (Eigen::Index i = 0; i < 3; ++i) rhs(r, i) = -laplacian(free[r], static_cast<Eigen::Index>(anchors[i]));
  }
  const Eigen::MatrixXd reference = lff.fullPivLu().solve(rhs);
  for (Eigen::Index r = 0; r < nf; ++r) {
    for (Eigen::Index i = 0; i < 3; ++i) {
      EXPECT_NEAR(w.at(static_cast<std::size_t>(free[r]))[i], reference(r, i), 1e-10);
    }
  }
}

// Moving, turning and scaling the mesh and the probes together changes no weight: the
// anchors are the same vertices and the cotangents the same angles. (The centres are
// placed with no near-tie for their nearest vertex, which rounding could break either way.)
TEST(HarmonicWeights, InvariantUnderSimilarity) {
  TriangleMesh mesh = icosphere(2);
  std::vector<Vec3> centres = {{1.2, 0.1, 0.0}, {0.05, -1.1, 0.3}, {-0.2, 0.3, 1.3}};
  const HarmonicWeights before = harmonic_weights(mesh, centres);
  RandomGeometry random(3);
  const Mat3 rotation = random.rotation();
  auto move = [&](Vec3& x) { x = 4.5 * (rotation * x) + Vec3(10.0, -3.0, 0.5); };
  for (Vec3& v : mesh.vertices) move(v);
  for (Vec3& c : centres) move(c);
  const HarmonicWeights after = harmonic_weights(mesh, centres);
  ASSERT_EQ(after.weights.size(), before.weights.size());
  for (std::size_t k = 0; k < before.weights.size(); ++k) {
    EXPECT_NEAR(after.weights[k], before.weights[k], 1e-10);
  }
}

TEST(HarmonicWeights, ZeroProbesGiveNoWeights) {
  const HarmonicWeights w = harmonic_weights(grid_mesh(2, 2, 1.0), {});
  EXPECT_EQ(w.probe_count, 0u);
  EXPECT_TRUE(w.weights.empty());
}

// One probe takes everything, even an unanchored component and an isolated vertex.
TEST(HarmonicWeights, OneProbeIsOneEverywhere) {
  TriangleMesh mesh = disjoint_union(grid_mesh(3, 3, 1.0), translated(grid_mesh(2, 2, 1.0), {5, 0, 0}));
  mesh.vertices.push_back({9, 9, 9});
  const std::vector<Vec3> centres = {{0.5, 0.5, 0.2}};
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  ASSERT_EQ(w.weights.size(), mesh.vertices.size());
  for (const double x : w.weights) EXPECT_EQ(x, 1.0);
  EXPECT_EQ(w.unanchored_components, 1u);
  EXPECT_EQ(w.isolated_vertices, 1u);
}

// Two probes whose nearest vertex is the same vertex share it: 1/2 each there. Their
// boundary values then agree everywhere, so their fields are the same field, and no NaN
// comes of the tie.
TEST(HarmonicWeights, ProbesSharingTheirNearestVertexSplitIt) {
  const TriangleMesh mesh = jittered_grid(8, 3);
  const std::vector<Vec3> centres = {mesh.vertices[10] + Vec3(0.01, 0.0, 0.1),
                                     mesh.vertices[10] + Vec3(-0.01, 0.01, 0.05),
                                     mesh.vertices[70] + Vec3(0.0, 0.0, 0.1)};
  ASSERT_EQ(nearest_vertex(mesh, centres[0]), 10u);
  ASSERT_EQ(nearest_vertex(mesh, centres[1]), 10u);
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  expect_partition_of_unity(w, mesh.vertices.size());
  EXPECT_EQ(w.shared_anchor_vertices, 1u);
  EXPECT_EQ(w.at(10)[0], 0.5);
  EXPECT_EQ(w.at(10)[1], 0.5);
  EXPECT_EQ(w.at(10)[2], 0.0);
  EXPECT_EQ(w.at(70)[2], 1.0);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) EXPECT_NEAR(w.at(v)[0], w.at(v)[1], 1e-14);
}

// Every probe on one vertex: the boundary values are 1/P for all, so is every weight.
TEST(HarmonicWeights, AllProbesOnOneVertexShareTheMeshEvenly) {
  const TriangleMesh mesh = icosphere(1);
  const std::vector<Vec3> centres(3, mesh.vertices[5] * 1.5);
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  expect_partition_of_unity(w, mesh.vertices.size());
  EXPECT_EQ(w.shared_anchor_vertices, 1u);
  for (const double x : w.weights) EXPECT_NEAR(x, 1.0 / 3.0, 1e-12);
}

// A component holding one probe's anchor belongs to that probe: the only boundary value
// there is its 1 (the other probes' 0s lie in the other component).
TEST(HarmonicWeights, EachComponentBelongsToTheProbesAnchoredOnIt) {
  const TriangleMesh a = grid_mesh(4, 4, 1.0);
  const TriangleMesh mesh = disjoint_union(a, translated(grid_mesh(3, 3, 1.0), {5, 0, 0}));
  const std::vector<Vec3> centres = {{0.1, 0.1, 0.1}, {5.5, 0.5, 0.1}, {0.9, 0.9, 0.1}};
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  expect_partition_of_unity(w, mesh.vertices.size());
  EXPECT_EQ(w.unanchored_components, 0u);
  for (std::size_t v = a.vertices.size(); v < mesh.vertices.size(); ++v) {
    EXPECT_EQ(w.at(v)[0], 0.0);
    EXPECT_NEAR(w.at(v)[1], 1.0, 1e-12);
    EXPECT_EQ(w.at(v)[2], 0.0);
  }
  for (std::size_t v = 0; v < a.vertices.size(); ++v) EXPECT_EQ(w.at(v)[1], 0.0);
}

// A component no probe is nearest to would leave L_ff singular; each probe then also
// anchors at its nearest vertex of that component, where it takes 1 exactly.
TEST(HarmonicWeights, UnanchoredComponentGetsAnchorsOfItsOwn) {
  const TriangleMesh a = grid_mesh(4, 4, 1.0);
  const TriangleMesh b = translated(grid_mesh(4, 4, 1.0), {5, 0, 0});
  const TriangleMesh mesh = disjoint_union(a, b);
  const std::vector<Vec3> centres = {{0.1, 0.1, 0.1}, {0.9, 0.9, 0.1}};
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  expect_partition_of_unity(w, mesh.vertices.size());
  EXPECT_EQ(w.unanchored_components, 1u);
  EXPECT_EQ(w.shared_anchor_vertices, 0u);
  // In b, probe 0 is nearest to (5, 0) and probe 1 to (5, 1): b's vertices (0, 0), (0, 4).
  const std::size_t first = a.vertices.size();
  EXPECT_EQ(w.at(first + 0)[0], 1.0);
  EXPECT_EQ(w.at(first + 20)[1], 1.0);
  // A field across b, not a constant.
  EXPECT_GT(w.at(first + 4)[1], 0.0);
  EXPECT_LT(w.at(first + 4)[1], 1.0);
}

// A vertex in no face (or only in faces of zero area) has no Laplacian row: it goes whole
// to its nearest probe, and the rest of the mesh solves as if it were not there.
TEST(HarmonicWeights, IsolatedVerticesGoToTheirNearestProbe) {
  const TriangleMesh clean = grid_mesh(5, 5, 1.0);
  TriangleMesh mesh = clean;
  mesh.vertices.push_back({3.0, 3.0, 0.0});    // 36: in no face, nearest probe 1
  mesh.vertices.push_back({-2.0, -2.0, 0.0});  // 37: only in a zero-area face, nearest probe 0
  mesh.vertices.push_back({std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0});  // 38
  mesh.triangles.push_back({37, 37, 0});
  mesh.triangles.push_back({38, 1, 2});
  const std::vector<Vec3> centres = {{0.0, 0.0, 0.1}, {1.0, 1.0, 0.1}};
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  expect_partition_of_unity(w, mesh.vertices.size());
  EXPECT_EQ(w.isolated_vertices, 3u);
  EXPECT_EQ(w.at(36)[1], 1.0);
  EXPECT_EQ(w.at(37)[0], 1.0);
  const HarmonicWeights reference = harmonic_weights(clean, centres);
  for (std::size_t k = 0; k < reference.weights.size(); ++k) {
    EXPECT_EQ(w.weights[k], reference.weights[k]);
  }
}

// No face of non-zero area at all: every vertex is isolated, nothing is solved.
TEST(HarmonicWeights, NoUsableFaceLeavesNearestProbes) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  mesh.triangles = {{0, 1, 2}};  // collinear
  const std::vector<Vec3> centres = {{0, 0, 0}, {2, 0, 0}};
  const HarmonicWeights w = harmonic_weights(mesh, centres);
  EXPECT_EQ(w.isolated_vertices, 3u);
  EXPECT_EQ(w.at(0)[0], 1.0);
  EXPECT_EQ(w.at(1)[0], 1.0);  // equidistant: the first probe
  EXPECT_EQ(w.at(2)[1], 1.0);
}

TEST(HarmonicWeights, RejectsANonFiniteCentre) {
  const std::vector<Vec3> centres = {{0, 0, 0}, {std::numeric_limits<double>::infinity(), 0, 0}};
  EXPECT_THROW(harmonic_weights(grid_mesh(2, 2, 1.0), centres), InputError);
}

}  // namespace
}  // namespace probedeform::mesh
