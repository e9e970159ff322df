#include "mesh/cotangent_laplacian.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "mesh/mesh_test_support.hpp"
#include "support/random_rig.hpp"

namespace probedeform::mesh {
namespace {

using probedeform::testing::RandomGeometry;
using testing::grid_mesh;
using testing::icosphere;

Eigen::MatrixXd dense(const SparseMatrix& m) { return Eigen::MatrixXd(m); }

// Largest |L_ij| with i != j and L_ij > 0 (an edge weight that came out negative).
double largest_positive_off_diagonal(const SparseMatrix& m) {
  double largest = 0.0;
  for (Eigen::Index j = 0; j < m.outerSize(); ++j) {
    for (SparseMatrix::InnerIterator it(m, j); it; ++it) {
      if (it.row() != j) largest = std::max(largest, it.value());
    }
  }
  return largest;
}

// The unit sphere with each vertex pushed radially by up to ±30%: closed, irregular, with
// obtuse angles, so the test does not lean on the icosphere's near-uniformity.
TriangleMesh bumpy_sphere(unsigned seed) {
  TriangleMesh mesh = icosphere(3);
  RandomGeometry random(seed);
  for (Vec3& v : mesh.vertices) v *= random.uniform(0.7, 1.3);
  return mesh;
}

// A grid of [0, 1]² whose interior vertices are moved in the plane by up to 0.2 of the
// spacing (the triangles keep their orientation), then the whole is turned into a random
// plane of 3D space. `frame`: the plane's two in-plane axes.
TriangleMesh jittered_planar_grid(int n, unsigned seed, Mat3& frame) {
  TriangleMesh mesh = grid_mesh(n, n, 1.0);
  RandomGeometry random(seed);
  const double jitter = 0.2 / n;
  for (int j = 1; j < n; ++j) {
    for (int i = 1; i < n; ++i) {
      Vec3& v = mesh.vertices[static_cast<std::size_t>(j * (n + 1) + i)];
      v += Vec3(random.uniform(-jitter, jitter), random.uniform(-jitter, jitter), 0.0);
    }
  }
  frame = random.rotation();
  for (Vec3& v : mesh.vertices) v = frame * v + Vec3(0.5, -1.0, 2.0);
  return mesh;
}

// Two right isosceles triangles making the unit square, split along 0-2:
//   3 --- 2
//   |   / |
//   | /   |
//   0 --- 1
// Each side is opposite a 45° corner (cot = 1) in its one triangle: L = -1/2. The diagonal
// is opposite the two right angles (cot = 0): L_02 = 0. 1 and 3 share no edge. Each
// vertex's diagonal is minus its row: 1.
TEST(CotangentLaplacian, UnitSquareByHand) {
  TriangleMesh square;
  square.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  Eigen::Matrix4d expected;
  expected << 1.0, -0.5, 0.0, -0.5,  //
      -0.5, 1.0, -0.5, 0.0,          //
      0.0, -0.5, 1.0, -0.5,          //
      -0.5, 0.0, -0.5, 1.0;
  const SparseMatrix laplacian = cotangent_laplacian(square);
  EXPECT_LT((dense(laplacian) - expected).cwiseAbs().maxCoeff(), 1e-15);
  // The clamped matrix is the same: no edge weight is negative.
  EXPECT_LT((dense(cotangent_laplacian(square, {.clamp_negative_weights = true})) - expected).cwiseAbs().maxCoeff(),
            1e-15);
}

// A flat kite: edge 0-1 from (0,0) to (2,0), apexes 2 = (1, 0.2) and 3 = (1, -0.2). The
// angle at each apex has cos/sin = ((-1)(1) + 0.2²) / (2 · 0.2) = -2.4, so w_01 =
// (-2.4 - 2.4) / 2 = -2.4 and L_01 = +2.4. The four sides are opposite corners with
// cot = (2 · 1) / 0.4 = 5: L = -2.5. L_00 = -(2.4 - 2.5 - 2.5) = 2.6. Clamped, L_01 = 0
// and L_00 = 5.
TEST(CotangentLaplacian, ObtuseKiteByHandAndClamped) {
  TriangleMesh kite;
  kite.vertices = {{0, 0, 0}, {2, 0, 0}, {1, 0.2, 0}, {1, -0.2, 0}};
  kite.triangles = {{0, 1, 2}, {1, 0, 3}};
  Eigen::Matrix4d exact;
  exact << 2.6, 2.4, -2.5, -2.5,  //
      2.4, 2.6, -2.5, -2.5,       //
      -2.5, -2.5, 5.0, 0.0,       //
      -2.5, -2.5, 0.0, 5.0;
  EXPECT_LT((dense(cotangent_laplacian(kite)) - exact).cwiseAbs().maxCoeff(), 1e-12);

  Eigen::Matrix4d clamped = exact;
  clamped(0, 1) = clamped(1, 0) = 0.0;
  clamped(0, 0) = clamped(1, 1) = 5.0;
  const SparseMatrix laplacian = cotangent_laplacian(kite, {.clamp_negative_weights = true});
  EXPECT_LT((dense(laplacian) - clamped).cwiseAbs().maxCoeff(), 1e-12);
}

// Clamping acts on the edge's summed weight, not on each triangle's share: with apex 3 at
// (1, -10) its corner has cot = ((-1)(1) + 10²) / 20 = 4.95, so w_01 = (-2.4 + 4.95) / 2 =
// 1.275 > 0 and the clamped L_01 stays -1.275, though triangle 0-1-2 alone is obtuse.
TEST(CotangentLaplacian, ClampsTheSummedEdgeWeight) {
  TriangleMesh kite;
  kite.vertices = {{0, 0, 0}, {2, 0, 0}, {1, 0.2, 0}, {1, -10, 0}};
  kite.triangles = {{0, 1, 2}, {1, 0, 3}};
  const SparseMatrix laplacian = cotangent_laplacian(kite, {.clamp_negative_weights = true});
  EXPECT_NEAR(laplacian.coeff(0, 1), -1.275, 1e-12);
  EXPECT_NEAR(laplacian.coeff(1, 0), -1.275, 1e-12);
}

// L·1 = 0 (constants are harmonic) and L = L^T on a closed, irregular mesh, clamped or
// not; the clamped matrix has no positive off-diagonal and is positive semi-definite
// (diagonally dominant with a non-negative diagonal).
TEST(CotangentLaplacian, ClosedMeshRowsSumToZeroAndSymmetric) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const TriangleMesh mesh = bumpy_sphere(seed);
    const auto n = static_cast<Eigen::Index>(mesh.vertices.size());
    for (bool clamp : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " clamp " << clamp);
      const SparseMatrix laplacian = cotangent_laplacian(mesh, {.clamp_negative_weights = clamp});
      ASSERT_EQ(laplacian.rows(), n);
      ASSERT_EQ(laplacian.cols(), n);
      const double scale = laplacian.coeffs().cwiseAbs().maxCoeff();
      EXPECT_LT((laplacian * Eigen::VectorXd::Ones(n)).cwiseAbs().maxCoeff(), 1e-13 * scale);
      const SparseMatrix transpose = laplacian.transpose();
      EXPECT_LE(SparseMatrix(laplacian - transpose).coeffs().cwiseAbs().maxCoeff(), 1e-15 * scale);
      // Every vertex is in a face: a positive diagonal.
      EXPECT_GT(laplacian.diagonal().minCoeff(), 0.0);
      if (clamp) {
        EXPECT_EQ(largest_positive_off_diagonal(laplacian), 0.0);
        RandomGeometry random(seed);
        for (int trial = 0; trial < 5; ++trial) {
          Eigen::VectorXd x(n);
          for (Eigen::Index v = 0; v < n; ++v) x[v] = random.uniform(-1.0, 1.0);
          EXPECT_GE(x.dot(laplacian * x), -1e-12 * scale);
        }
      }
    }
  }
  // The bumps make some edge weights negative, so the clamp above was not vacuous.
  EXPECT_GT(largest_positive_off_diagonal(cotangent_laplacian(bumpy_sphere(1))), 0.0);
}

// Linear precision: on a planar mesh the cotangent formula is exact for linear functions,
// (L f)_v = 0 at every interior vertex for f = a·p, whatever the triangulation (each
// vertex's cotangent weights reproduce its position from its ring). At the boundary it
// is not: there (L f)_v is the flux through the boundary, checked to be non-zero.
TEST(CotangentLaplacian, LinearFunctionsAreHarmonicInsideAPlanarMesh) {
  const int n = 8;
  Mat3 frame;
  const TriangleMesh mesh = jittered_planar_grid(n, 7, frame);
  const SparseMatrix laplacian = cotangent_laplacian(mesh);
  const auto count = static_cast<Eigen::Index>(mesh.vertices.size());
  for (int axis = 0; axis < 2; ++axis) {
    // f = the coordinate along one in-plane axis (plus an offset: constants are free).
    Eigen::VectorXd f(count);
    for (Eigen::Index v = 0; v < count; ++v) {
      f[v] = frame.col(axis).dot(mesh.vertices[static_cast<std::size_t>(v)]) + 3.0;
    }
    const Eigen::VectorXd lf = laplacian * f;
    double boundary_largest = 0.0;
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) {
        const Eigen::Index v = j * (n + 1) + i;
        const bool interior = i > 0 && i < n && j > 0 && j < n;
        if (interior) {
          EXPECT_NEAR(lf[v], 0.0, 1e-12) << "vertex " << v;
        } else {
          boundary_largest = std::max(boundary_largest, std::abs(lf[v]));
        }
      }
    }
    EXPECT_GT(boundary_largest, 0.1);
  }
}

// fᵀ L f is the Dirichlet energy ∫|∇f|² of the piecewise linear f. For f = the x
// coordinate on any triangulation of [0, 1]², |∇f| = 1 everywhere: the energy is the
// area, 1. Checks the overall scale (the 1/2 in L_ij), which L·1 = 0 cannot.
TEST(CotangentLaplacian, DirichletEnergyOfALinearFunctionIsTheArea) {
  const TriangleMesh mesh = grid_mesh(5, 3, 1.0);
  const SparseMatrix laplacian = cotangent_laplacian(mesh);
  Eigen::VectorXd f(static_cast<Eigen::Index>(mesh.vertices.size()));
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    f[static_cast<Eigen::Index>(v)] = mesh.vertices[v].x();
  }
  EXPECT_NEAR(f.dot(laplacian * f), 1.0, 1e-13);
}

// Cotangents are functions of angles: a similarity (rotation, uniform scale, translation)
// of the mesh changes nothing.
TEST(CotangentLaplacian, InvariantUnderSimilarity) {
  TriangleMesh mesh = bumpy_sphere(4);
  const SparseMatrix before = cotangent_laplacian(mesh);
  RandomGeometry random(4);
  const Mat3 rotation = random.rotation();
  for (Vec3& v : mesh.vertices) v = 37.0 * (rotation * v) + Vec3(-5.0, 2.0, 100.0);
  const SparseMatrix after = cotangent_laplacian(mesh);
  EXPECT_LT((dense(after) - dense(before)).cwiseAbs().maxCoeff(), 1e-11 * before.coeffs().cwiseAbs().maxCoeff());
}

// A zero-area face (collinear corners, a repeated index, a NaN corner) adds nothing, and
// a vertex in no face keeps an empty row: the matrix of the square is unchanged and has
// no NaN.
TEST(CotangentLaplacian, ZeroAreaFacesAndIsolatedVerticesAddNothing) {
  TriangleMesh square;
  square.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  const Eigen::MatrixXd expected = dense(cotangent_laplacian(square));

  TriangleMesh broken = square;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  broken.vertices.push_back({0.5, 0.5, 0.0});  // 4: on the diagonal 0-2
  broken.vertices.push_back({7.0, 7.0, 7.0});  // 5: in no face
  broken.vertices.push_back({nan, 0.0, 0.0});  // 6: only in a face with a NaN corner
  broken.vertices.push_back({2.0, 0.0, 0.0});  // 7: only in a face of a repeated index
  broken.triangles.push_back({0, 4, 2});       // collinear: zero area
  broken.triangles.push_back({1, 6, 2});
  broken.triangles.push_back({1, 7, 7});
  const SparseMatrix laplacian = cotangent_laplacian(broken);
  ASSERT_EQ(laplacian.rows(), 8);
  EXPECT_TRUE(dense(laplacian).allFinite());
  EXPECT_EQ((dense(laplacian).topLeftCorner(4, 4) - expected).cwiseAbs().maxCoeff(), 0.0);
  for (Eigen::Index v = 4; v < 8; ++v) EXPECT_EQ(laplacian.col(v).nonZeros(), 0) << v;
  EXPECT_EQ(dense(laplacian).bottomRows(4).cwiseAbs().maxCoeff(), 0.0);
}

TEST(CotangentLaplacian, EmptyMesh) {
  const SparseMatrix laplacian = cotangent_laplacian(TriangleMesh{});
  EXPECT_EQ(laplacian.rows(), 0);
  EXPECT_EQ(laplacian.cols(), 0);
}

// The support mesh the closed-mesh tests rely on: every edge in exactly two triangles,
// wound outwards, Euler characteristic 2.
TEST(MeshTestSupport, IcosphereIsClosedAndOutward) {
  const TriangleMesh mesh = icosphere(2);
  EXPECT_EQ(mesh.vertices.size(), 162u);
  EXPECT_EQ(mesh.triangles.size(), 320u);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const Triangle& t : mesh.triangles) {
    EXPECT_GT(area_vector(mesh, t).dot(centroid(mesh, t)), 0.0);
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  // Consistently wound and closed: each directed edge once, its reverse once.
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(directed.count({edge.second, edge.first}), 1u);
  }
  EXPECT_EQ(mesh.vertices.size() - directed.size() / 2 + mesh.triangles.size(), 2u);
}

}  // namespace
}  // namespace probedeform::mesh
