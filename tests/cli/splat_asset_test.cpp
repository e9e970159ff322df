// The bundled Gaussian-splat scene (assets/splats.ply, made by assets/make_assets.cpp): a
// 3DGS-layout file of SH degree 3 whose splats lie flat on their torus, long along the
// ring, and which its rig turns and stretches.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "cli/cli_support.hpp"
#include "io/ply.hpp"

namespace probedeform::testing {
namespace {

// The 3DGS reference code's property order.
std::vector<std::string> splat_layout() {
  std::vector<std::string> names = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int k = 0; k < 45; ++k) names.push_back("f_rest_" + std::to_string(k));
  for (const char* name : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    names.push_back(name);
  }
  return names;
}

TEST(SplatAsset, IsThe3dgsLayoutInFloat) {
  const io::PlyFile file = io::PlyFile::load(asset("splats.ply"));
  std::vector<std::string> names;
  for (const io::AttributeInfo& a : file.attributes()) {
    names.push_back(a.name);
    EXPECT_EQ(a.type, io::ScalarType::Float32) << a.name;
  }
  EXPECT_EQ(names, splat_layout());
  EXPECT_GE(file.point_count(), 2000u);
  EXPECT_LE(file.point_count(), 5000u);
}

// Each splat's thinnest axis is the torus's normal at it (the ring of radius 1 about the y
// axis, tube 0.35), its longest the ring's direction; its thickness a fifth of its width
// or less; its rot a unit quaternion; its f_rest not all zero (view-dependent colour).
TEST(SplatAsset, SplatsLieFlatOnTheTorusLongAlongTheRing) {
  const io::PlyFile file = io::PlyFile::load(asset("splats.ply"));
  std::vector<std::vector<double>> column;
  for (const std::string& name : splat_layout()) column.push_back(file.read_scalar(name));
  const auto at = [&](int c, std::size_t i) { return column[static_cast<std::size_t>(c)][i]; };
  double view_dependent = 0.0;
  for (std::size_t i = 0; i < file.point_count(); ++i) {
    const Eigen::Vector3d p(at(0, i), at(1, i), at(2, i));
    const Eigen::Vector3d radial = Eigen::Vector3d(p.x(), 0.0, p.z()).normalized();
    const Eigen::Vector3d normal = (p - radial).normalized();
    const Eigen::Vector3d along_ring = Eigen::Vector3d::UnitY().cross(radial);
    const Eigen::Vector3d scale(at(55, i), at(56, i), at(57, i));
    const Eigen::Quaterniond q(at(58, i), at(59, i), at(60, i), at(61, i));
    ASSERT_NEAR(q.norm(), 1.0, 1e-6) << i;
    ASSERT_NEAR((p - radial).norm(), 0.35, 1e-5) << i;
    const Eigen::Matrix3d r = q.toRotationMatrix();
    int thin = 0, wide = 0;
    scale.minCoeff(&thin);
    scale.maxCoeff(&wide);
    EXPECT_GT(std::abs(r.col(thin).dot(normal)), 0.9999) << i;
    EXPECT_GT(std::abs(r.col(wide).dot(along_ring)), 0.9999) << i;
    EXPECT_LT(scale[thin], scale[wide] - std::log(5.0)) << i;
    for (int k = 9; k < 54; ++k) view_dependent = std::max(view_dependent, std::abs(at(k, i)));
  }
  EXPECT_GT(view_dependent, 0.1);
}

// The rig moves the splats and changes their shapes and view-dependent colours (the
// covariance and SH rules are tested in typed_attributes_test.cpp): deformed by the
// reference, x, z, scale, rot and f_rest change somewhere, f_dc and opacity nowhere. Every
// probe keeps the y axis (a turn about y, no stretch along it), so y stays, and so does
// band 1's y coefficient of each channel (f_rest_0, 15 and 30: -C1 y).
TEST(SplatAsset, TheRigTurnsAndStretchesIt) {
  const fs::path dir = scratch("splat_asset_rig");
  const RunResult r = run("deform " + asset("rigs/splats_twist.json") + " " + asset("splats.ply") + " -o " +
                              (dir / "out.ply").string() + " --backend cpu",
                          dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("Gaussian splats, SH degree 3"), std::string::npos) << r.err;
  const io::PlyFile in = io::PlyFile::load(asset("splats.ply"));
  const io::PlyFile out = io::PlyFile::load(dir / "out.ply");
  for (const std::string& name : splat_layout()) {
    if (name[0] == 'n') continue;  // zero normals stay zero
    const std::vector<double> a = in.read_scalar(name), b = out.read_scalar(name);
    const bool kept = name.rfind("f_dc", 0) == 0 || name == "opacity" || name == "y" || name == "f_rest_0" ||
                      name == "f_rest_15" || name == "f_rest_30";
    EXPECT_EQ(a == b, kept) << name;
  }
}

}  // namespace
}  // namespace probedeform::testing
