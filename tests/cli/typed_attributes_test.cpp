// Attributes that follow the deformation by type (pipeline/attribute_plan.hpp,
// pipeline/typed_attributes.hpp), run as a user would: Houdini's orient under a rigid rig, a
// stretch that leaves it alone, Gaussian splats' covariances and spherical harmonics, the
// errors of --attribute, and the simd backend's own J and R_J against the CPU reference's.
// Expected values are computed here, independently: Eigen's quaternions and matrices, not
// the rules under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cli/cli_support.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"
#include "util/seeded_random.hpp"

namespace probedeform::testing {
namespace {

using io::Column;

constexpr std::size_t kPoints = 40;

// One probe whose radius covers every point: with linear normalisation its weight is 1
// everywhere, so J is the probe's own linear part at every point.
std::string one_probe_rig(const std::string& pose) {
  return R"({"version": 1, "probes": [{"name": "p", "radius": 1000, "rest": {"position": [0.5, 0, 0]}, "pose": )" +
         pose + "}]}";
}

std::vector<float> random_floats(SeededRandom& random, double low, double high) {
  std::uniform_real_distribution<double> d(low, high);
  std::vector<float> v(kPoints);
  for (float& x : v) x = static_cast<float>(d(random));
  return v;
}

// Points with a velocity, an up vector and a unit orient (x y z w).
io::PlyFile houdini_points(SeededRandom& random) {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", kPoints);
  for (const char* name : {"x", "y", "z", "vx", "vy", "vz", "up_x", "up_y", "up_z"}) {
    vertex.add_property(name, Column(random_floats(random, -1, 1)));
  }
  std::vector<float> q[4];
  std::normal_distribution<double> normal;
  for (std::size_t p = 0; p < kPoints; ++p) {
    Eigen::Vector4d v(normal(random), normal(random), normal(random), normal(random));
    v.normalize();
    for (int k = 0; k < 4; ++k) q[k].push_back(static_cast<float>(v[k]));
  }
  const char* names[4] = {"orient_x", "orient_y", "orient_z", "orient_w"};
  for (int k = 0; k < 4; ++k) vertex.add_property(names[k], Column(q[k]));
  return file;
}

Eigen::Quaterniond orient_of(const io::PlyFile& file, std::size_t p) {
  return Eigen::Quaterniond(file.read_scalar("orient_w")[p], file.read_scalar("orient_x")[p],
                            file.read_scalar("orient_y")[p], file.read_scalar("orient_z")[p]);
}

// A rigid rig (a turn of 70 degrees about a tilted axis, and a move): every orient becomes
// the rig's rotation composed with it, on every backend, and the up vector turns too.
TEST(TypedAttributes, OrientFollowsARigidRigOnEveryBackend) {
  const fs::path dir = scratch("typed_orient");
  SeededRandom random(7);
  const io::PlyFile in = houdini_points(random);
  in.save(dir / "in.ply");
  write_text(dir / "rig.json",
             one_probe_rig(R"({"rotate": {"axis": [1, 2, 2], "degrees": 70}, "translate": [3, 0, 1]})"));
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(70.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 2).normalized()));
  for (const char* backend : {"cpu", "simd"}) {
    SCOPED_TRACE(backend);
    const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                                (dir / "out.ply").string() + " --backend " + backend,
                            dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
    for (std::size_t p = 0; p < kPoints; ++p) {
      const Eigen::Quaterniond expected = turn * orient_of(in, p);
      const Eigen::Quaterniond got = orient_of(out, p);
      // The same rotation (q and -q are one); float storage.
      EXPECT_NEAR(std::abs(expected.dot(got)), 1.0, 1e-6) << "point " << p;
      EXPECT_NEAR(got.norm(), 1.0, 1e-6);
      const Eigen::Vector3d up(in.read_scalar("up_x")[p], in.read_scalar("up_y")[p], in.read_scalar("up_z")[p]);
      const Eigen::Vector3d turned = turn * up;
      EXPECT_NEAR(out.read_scalar("up_x")[p], turned.x(), 1e-5);
      EXPECT_NEAR(out.read_scalar("up_y")[p], turned.y(), 1e-5);
      EXPECT_NEAR(out.read_scalar("up_z")[p], turned.z(), 1e-5);
    }
  }
}

// A stretch without rotation: R_J is the identity, so orient keeps every bit.
TEST(TypedAttributes, AStretchLeavesOrientAlone) {
  const fs::path dir = scratch("typed_stretch");
  SeededRandom random(8);
  const io::PlyFile in = houdini_points(random);
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"scale": [2, 0.5, 1.5]})"));
  const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                              (dir / "out.ply").string() + " --backend cpu",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  for (const char* name : {"orient_x", "orient_y", "orient_z", "orient_w"}) {
    EXPECT_EQ(out.read_scalar(name), in.read_scalar(name)) << name;
  }
  EXPECT_NE(out.read_scalar("x"), in.read_scalar("x"));  // the points did move
}

// --vector adds to the defaults: naming up keeps v turning.
TEST(TypedAttributes, VectorAddsAndNeverReplaces) {
  const fs::path dir = scratch("typed_vector");
  SeededRandom random(9);
  io::PlyFile in = houdini_points(random);
  auto* vertex = in.find_element("vertex");
  for (const char* name : {"wx", "wy", "wz"}) vertex->add_property(name, Column(random_floats(random, -1, 1)));
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"rotate": {"axis": [0, 0, 1], "degrees": 90}})"));
  const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                              (dir / "out.ply").string() + " --backend cpu --vector w",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  // A quarter turn about z: (x, y) -> (-y, x), for v (by default) and w (asked for).
  for (const char* prefix : {"v", "w"}) {
    const std::string p(prefix);
    for (std::size_t i = 0; i < kPoints; ++i) {
      EXPECT_NEAR(out.read_scalar(p + "x")[i], -in.read_scalar(p + "y")[i], 1e-6) << p;
      EXPECT_NEAR(out.read_scalar(p + "y")[i], in.read_scalar(p + "x")[i], 1e-6) << p;
    }
  }
}

// A 3DGS splat's properties of SH degree 3 beyond x y z: nx ny nz (zero), scale_* (log σ),
// rot_* (w x y z, unnormalised), f_dc, f_rest (15 per channel), opacity.
void add_splat_properties(io::PlyElement& vertex, SeededRandom& random) {
  for (const char* name : {"nx", "ny", "nz"}) vertex.add_property(name, Column(std::vector<float>(kPoints, 0.0f)));
  for (int k = 0; k < 3; ++k) vertex.add_property("f_dc_" + std::to_string(k), Column(random_floats(random, -1, 1)));
  for (int k = 0; k < 45; ++k)
    vertex.add_property("f_rest_" + std::to_string(k), Column(random_floats(random, -0.5, 0.5)));
  vertex.add_property("opacity", Column(random_floats(random, -3, 3)));
  for (int k = 0; k < 3; ++k) vertex.add_property("scale_" + std::to_string(k), Column(random_floats(random, -5, -1)));
  for (int k = 0; k < 4; ++k) vertex.add_property("rot_" + std::to_string(k), Column(random_floats(random, -2, 2)));
}

// A 3DGS splat file of SH degree 3.
io::PlyFile splat_file(SeededRandom& random) {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", kPoints);
  for (const char* name : {"x", "y", "z"}) vertex.add_property(name, Column(random_floats(random, -2, 2)));
  add_splat_properties(vertex, random);
  return file;
}

Eigen::Matrix3d covariance_of(const io::PlyFile& file, std::size_t p) {
  Eigen::Quaterniond q(file.read_scalar("rot_0")[p], file.read_scalar("rot_1")[p], file.read_scalar("rot_2")[p],
                       file.read_scalar("rot_3")[p]);
  q.normalize();
  const Eigen::Matrix3d r = q.toRotationMatrix();
  Eigen::Vector3d variances;
  for (int k = 0; k < 3; ++k) variances[k] = std::exp(2.0 * file.read_scalar("scale_" + std::to_string(k))[p]);
  return r * variances.asDiagonal() * r.transpose();
}

// Turned 90 degrees and stretched 2x: every splat's covariance is J Σ Jᵀ (compared as
// matrices: the scale and rot numbers are ambiguous), its new rot is unit with w >= 0,
// each SH band keeps its energy per channel (a rotation of a band is orthogonal) while the
// bands of degree 1 change, and f_dc and opacity keep every bit.
TEST(TypedAttributes, SplatCovariancesAndHarmonicsFollowJ) {
  const fs::path dir = scratch("typed_splats");
  SeededRandom random(10);
  const io::PlyFile in = splat_file(random);
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"scale": [2, 1, 1], "rotate": {"axis": [0, 0, 1], "degrees": 90}})"));
  const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                              (dir / "out.ply").string() + " --backend cpu",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("Gaussian splats, SH degree 3"), std::string::npos) << r.err;
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  // Scale along the rest axes, then turn: J = Rz(90) diag(2, 1, 1).
  const Eigen::Matrix3d j =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() * Eigen::Vector3d(2, 1, 1).asDiagonal();
  for (std::size_t p = 0; p < kPoints; ++p) {
    const Eigen::Matrix3d expected = j * covariance_of(in, p) * j.transpose();
    const Eigen::Matrix3d got = covariance_of(out, p);
    EXPECT_LT((got - expected).norm(), 1e-5 * expected.norm()) << "splat " << p;
    const Eigen::Vector4d rot(out.read_scalar("rot_0")[p], out.read_scalar("rot_1")[p], out.read_scalar("rot_2")[p],
                              out.read_scalar("rot_3")[p]);
    EXPECT_NEAR(rot.norm(), 1.0, 1e-6);
    EXPECT_GE(rot[0], 0.0);
    for (int channel = 0; channel < 3; ++channel) {
      int first = 0;
      for (int degree = 1; degree <= 3; ++degree) {
        const int size = 2 * degree + 1;
        double before = 0.0, after = 0.0, change = 0.0;
        for (int k = first; k < first + size; ++k) {
          const std::string name = "f_rest_" + std::to_string(15 * channel + k);
          before += in.read_scalar(name)[p] * in.read_scalar(name)[p];
          after += out.read_scalar(name)[p] * out.read_scalar(name)[p];
          change += std::abs(out.read_scalar(name)[p] - in.read_scalar(name)[p]);
        }
        EXPECT_NEAR(after, before, 1e-5) << "splat " << p << " channel " << channel << " degree " << degree;
        if (degree == 1) {
          EXPECT_GT(change, 0.0);
        }
        first += size;
      }
    }
  }
  for (const char* name : {"f_dc_0", "f_dc_1", "f_dc_2", "opacity"})
    EXPECT_EQ(out.read_scalar(name), in.read_scalar(name));
}

// A rig that only moves: nothing but x y z changes, bit for bit.
TEST(TypedAttributes, ATranslationChangesOnlyPositions) {
  const fs::path dir = scratch("typed_translate");
  SeededRandom random(11);
  const io::PlyFile in = splat_file(random);
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"translate": [1, -2, 0.5]})"));
  const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                              (dir / "out.ply").string() + " --backend cpu",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  for (const auto& attribute : in.attributes()) {
    const bool position = attribute.name == "x" || attribute.name == "y" || attribute.name == "z";
    if (!position) {
      EXPECT_EQ(out.read_scalar(attribute.name), in.read_scalar(attribute.name)) << attribute.name;
    }
  }
}

// --write-jacobian writes J itself, row by row (here the one probe's linear part, the
// same at every point); --velocity-from-motion adds v where there is none: a still rig's
// motion is zero. Both in PLY and in VDB (mat3s, vec3s); XYZ cannot hold them.
TEST(TypedAttributes, WriteJacobianAndAddedVelocity) {
  const fs::path dir = scratch("typed_jacobian");
  SeededRandom random(13);
  io::PlyFile in;
  auto& vertex = in.add_element("vertex", kPoints);
  for (const char* name : {"x", "y", "z"}) vertex.add_property(name, Column(random_floats(random, -1, 1)));
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"scale": [2, 1, 1], "rotate": {"axis": [0, 0, 1], "degrees": 90}})"));
  const Eigen::Matrix3d j =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() * Eigen::Vector3d(2, 1, 1).asDiagonal();
  const std::string rig = (dir / "rig.json").string();
  const RunResult ply = run("deform " + rig + " " + (dir / "in.ply").string() + " -o " + (dir / "out.ply").string() +
                                " --backend simd --write-jacobian J --velocity-from-motion",
                            dir);
  ASSERT_EQ(ply.status, 0) << ply.err;
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const std::vector<double> column = out.read_scalar("J_" + std::to_string(r) + std::to_string(c));
      for (double value : column) EXPECT_NEAR(value, j(r, c), 1e-6) << r << c;
    }
  }
  for (const char* name : {"vx", "vy", "vz"}) {
    for (double value : out.read_scalar(name)) EXPECT_EQ(value, 0.0) << name;  // the rig does not move
  }
  // The same in VDB: J as mat3s, v as vec3s, read back through convert.
  ASSERT_EQ(run("convert " + (dir / "in.ply").string() + " " + (dir / "in.vdb").string(), dir).status, 0);
  const RunResult vdb = run("deform " + rig + " " + (dir / "in.vdb").string() + " -o " + (dir / "out.vdb").string() +
                                " --backend cpu --write-jacobian J --velocity-from-motion",
                            dir);
  ASSERT_EQ(vdb.status, 0) << vdb.err;
  const RunResult info = run("info " + (dir / "out.vdb").string(), dir);
  EXPECT_NE(info.out.find("attribute J: mat3s"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("attribute v: vec3s"), std::string::npos) << info.out;
  ASSERT_EQ(run("convert " + (dir / "out.vdb").string() + " " + (dir / "back.ply").string(), dir).status, 0);
  const io::PlyFile back = io::PlyFile::load(dir / "back.ply");
  for (double value : back.read_scalar("J_00")) EXPECT_NEAR(value, j(0, 0), 1e-6);
  for (double value : back.read_scalar("J_10")) EXPECT_NEAR(value, j(1, 0), 1e-6);
  // A format that cannot hold a new attribute says so, naming the file and the option.
  write_text(dir / "in.xyz", "0 0 0\n1 1 1\n");
  expect_one_error_line(run("deform " + rig + " " + (dir / "in.xyz").string() + " -o " + (dir / "out.xyz").string() +
                                " --write-jacobian J",
                            dir),
                        "--write-jacobian");
}

// A splat scene as a VDB point grid (convert groups scale_*, rot_*, f_rest_* into arrays):
// the same rules, the same covariances as from the PLY.
TEST(TypedAttributes, SplatsInAVdbFollowJToo) {
  const fs::path dir = scratch("typed_splats_vdb");
  SeededRandom random(14);
  const io::PlyFile in = splat_file(random);
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"scale": [2, 1, 1], "rotate": {"axis": [0, 0, 1], "degrees": 90}})"));
  ASSERT_EQ(
      run("convert " + (dir / "in.ply").string() + " " + (dir / "in.vdb").string() + " --position-codec null", dir)
          .status,
      0);
  const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.vdb").string() + " -o " +
                              (dir / "out.vdb").string() + " --backend cpu",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("Gaussian splats, SH degree 3"), std::string::npos) << r.err;
  ASSERT_EQ(run("convert " + (dir / "in.vdb").string() + " " + (dir / "in_back.ply").string(), dir).status, 0);
  ASSERT_EQ(run("convert " + (dir / "out.vdb").string() + " " + (dir / "out.ply").string(), dir).status, 0);
  const io::PlyFile before = io::PlyFile::load(dir / "in_back.ply"), after = io::PlyFile::load(dir / "out.ply");
  const Eigen::Matrix3d j =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() * Eigen::Vector3d(2, 1, 1).asDiagonal();
  // The VDB's point order is its own: match the points by their deformed positions.
  ASSERT_EQ(before.point_count(), after.point_count());
  std::size_t matched = 0;
  for (std::size_t p = 0; p < before.point_count(); ++p) {
    const Eigen::Vector3d moved =
        j * (Eigen::Vector3d(before.read_scalar("x")[p], before.read_scalar("y")[p], before.read_scalar("z")[p]) -
             Eigen::Vector3d(0.5, 0, 0)) +
        Eigen::Vector3d(0.5, 0, 0);
    for (std::size_t q = 0; q < after.point_count(); ++q) {
      const Eigen::Vector3d at(after.read_scalar("x")[q], after.read_scalar("y")[q], after.read_scalar("z")[q]);
      if ((at - moved).norm() > 1e-4) continue;
      const Eigen::Matrix3d expected = j * covariance_of(before, p) * j.transpose();
      EXPECT_LT((covariance_of(after, q) - expected).norm(), 1e-5 * expected.norm()) << "splat " << p;
      ++matched;
      break;
    }
  }
  EXPECT_EQ(matched, before.point_count());
}

// --splats off carries them unchanged; --attribute's errors are one line naming it.
TEST(TypedAttributes, SplatsOffAndAttributeErrors) {
  const fs::path dir = scratch("typed_errors");
  SeededRandom random(12);
  const io::PlyFile in = splat_file(random);
  in.save(dir / "in.ply");
  write_text(dir / "rig.json", one_probe_rig(R"({"rotate": {"axis": [0, 0, 1], "degrees": 90}})"));
  const std::string base = "deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                           (dir / "out.ply").string() + " --backend cpu ";
  const RunResult off = run(base + "--splats off", dir);
  ASSERT_EQ(off.status, 0) << off.err;
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  EXPECT_EQ(out.read_scalar("rot_1"), in.read_scalar("rot_1"));
  EXPECT_EQ(out.read_scalar("f_rest_0"), in.read_scalar("f_rest_0"));
  fs::remove(dir / "out.ply");
  expect_one_error_line(run(base + "--attribute opacity=colour", dir), "--attribute opacity=colour");
  expect_one_error_line(run(base + "--attribute orient=quaternion", dir), "orient");
  expect_one_error_line(run(base + "--attribute f_dc=matrix", dir), "f_dc");
  expect_one_error_line(run(base + "--attribute novalue", dir), "--attribute");
  expect_one_error_line(run(base + "--splats maybe", dir), "--splats");
  EXPECT_FALSE(fs::exists(dir / "out.ply"));
}

// --- the simd backend's own J and R_J (lie), against the CPU reference ------------------

// Three probes with radii that overlap, so that J varies from point to point: a turn of 720
// + 40 degrees (the rig's axis and angle: two full turns kept) with a stretch, a sheared
// stretch, and a turn near 180 degrees with a move; inverse weights.
std::string varied_rig(const std::string& blend) {
  return R"({"version": 1, "blend": ")" + blend + R"(", "probes": [
  {"name": "a", "radius": 1.5, "rest": {"position": [-1, 0, 0]},
   "pose": {"rotate": {"axis": [0, 0, 1], "degrees": 760}, "scale": [1.8, 1, 0.7]}},
  {"name": "b", "radius": 1.5, "rest": {"position": [1, 0.5, 0]},
   "pose": {"matrix": [1.2, 0.4, 0, 1.3, 0, 0.9, 0.3, 0.5, 0, 0, 1.1, -0.2, 0, 0, 0, 1]}},
  {"name": "c", "radius": 2, "rest": {"position": [0, -1, 1]},
   "pose": {"rotate": {"axis": [1, 1, 0], "degrees": 179}, "translate": [0, 0.5, 0]}}]})";
}

Eigen::Matrix3d matrix_of(const io::PlyFile& file, const std::string& name, std::size_t p) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = file.read_scalar(name + "_" + std::to_string(r) + std::to_string(c))[p];
  }
  return m;
}

struct BackendRuns {
  io::PlyFile in, simd, cpu;
  std::string simd_err;
};

// A Houdini-style cache (v, up, orient) with a 3x3 transform and a splat's shape and colours,
// deformed by varied_rig on simd and on cpu, with --write-jacobian J.
BackendRuns deform_on_both(const std::string& test, const std::string& blend) {
  const fs::path dir = scratch(test);
  SeededRandom random(41);
  BackendRuns runs;
  runs.in = houdini_points(random);
  auto& vertex = *runs.in.find_element("vertex");
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      vertex.add_property("transform_" + std::to_string(r) + std::to_string(c), Column(random_floats(random, -1, 1)));
    }
  }
  add_splat_properties(vertex, random);
  runs.in.save(dir / "in.ply");
  write_text(dir / "rig.json", varied_rig(blend));
  for (const std::string backend : {"simd", "cpu"}) {
    const RunResult r = run("deform " + (dir / "rig.json").string() + " " + (dir / "in.ply").string() + " -o " +
                                (dir / (backend + ".ply")).string() + " --backend " + backend +
                                " --attribute transform=matrix --write-jacobian J",
                            dir);
    EXPECT_EQ(r.status, 0) << backend << ": " << r.err;
    if (backend == "simd") runs.simd_err = r.err;
  }
  runs.simd = io::PlyFile::load(dir / "simd.ply");
  runs.cpu = io::PlyFile::load(dir / "cpu.ply");
  return runs;
}

// lie: the simd backend's J and R_J are its own float kernel's, and every rule's result is
// within float's accuracy of the reference's (J carries about 1e-6 of its size): J itself,
// the transform (J M), orient (by the angle between the quaternions, on the same side), v
// and up, the covariances (J Σ Jᵀ, as matrices) and the harmonics (rotated by R_J). It
// does not say that the CPU reference computes them.
TEST(TypedAttributes, SimdAgreesWithTheCpuReference) {
  constexpr double kTolerance = 2e-5;
  const BackendRuns runs = deform_on_both("typed_simd_lie", "lie");
  EXPECT_EQ(runs.simd_err.find("CPU reference"), std::string::npos) << runs.simd_err;
  EXPECT_NE(runs.simd_err.find("Gaussian splats, SH degree 3"), std::string::npos) << runs.simd_err;
  double largest_j_change = 0.0;
  for (std::size_t p = 0; p < kPoints; ++p) {
    SCOPED_TRACE("point " + std::to_string(p));
    const Eigen::Matrix3d j = matrix_of(runs.cpu, "J", p);
    EXPECT_LT((matrix_of(runs.simd, "J", p) - j).norm(), kTolerance * std::max(1.0, j.norm()));
    largest_j_change = std::max(largest_j_change, (j - matrix_of(runs.cpu, "J", 0)).norm());
    const Eigen::Matrix3d transform = matrix_of(runs.cpu, "transform", p);
    EXPECT_LT((matrix_of(runs.simd, "transform", p) - transform).norm(), kTolerance * std::max(1.0, transform.norm()));
    EXPECT_LT(orient_of(runs.simd, p).angularDistance(orient_of(runs.cpu, p)), kTolerance);
    EXPECT_EQ(runs.simd.read_scalar("orient_w")[p] >= 0.0, runs.cpu.read_scalar("orient_w")[p] >= 0.0);
    for (const char* name : {"vx", "vy", "vz", "up_x", "up_y", "up_z"}) {
      EXPECT_NEAR(runs.simd.read_scalar(name)[p], runs.cpu.read_scalar(name)[p], kTolerance) << name;
    }
    const Eigen::Matrix3d sigma = covariance_of(runs.cpu, p);
    EXPECT_LT((covariance_of(runs.simd, p) - sigma).norm(), kTolerance * sigma.norm());
    for (int k = 0; k < 45; ++k) {
      const std::string name = "f_rest_" + std::to_string(k);
      EXPECT_NEAR(runs.simd.read_scalar(name)[p], runs.cpu.read_scalar(name)[p], kTolerance) << name;
    }
  }
  EXPECT_GT(largest_j_change, 0.5);  // J varies over the cloud: the comparison means something
  for (const char* name : {"f_dc_0", "f_dc_1", "f_dc_2", "opacity"}) {
    EXPECT_EQ(runs.simd.read_scalar(name), runs.in.read_scalar(name)) << name;
  }
}

// Another blend mode runs on the reference on the simd backend, J and R_J included: the
// same values as --backend cpu, bit for bit.
TEST(TypedAttributes, SimdOtherModesAreTheReferenceExactly) {
  const BackendRuns runs = deform_on_both("typed_simd_se3", "se3");
  EXPECT_NE(runs.simd_err.find("se3 runs on the CPU reference"), std::string::npos) << runs.simd_err;
  for (const auto& attribute : runs.cpu.attributes()) {
    EXPECT_EQ(runs.simd.read_scalar(attribute.name), runs.cpu.read_scalar(attribute.name)) << attribute.name;
  }
}

}  // namespace
}  // namespace probedeform::testing
