// `render` of a Gaussian-splat file (src/cli/render/splats.cpp, render/rasteriser.cpp), run
// as a user would: one splat of known covariance, seen head on, is drawn as the ellipse of
// its projected covariance at 2σ, whose pixels' second moments are that covariance itself
// (a uniform ellipse {uᵀ Σ⁻¹ u <= 4} has E[u uᵀ] = Σ); deformed, as J Σ Jᵀ; its colour
// from f_dc and its opacity from sigmoid(opacity). The expected covariances are computed
// here with Eigen's quaternions, not the code under test.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"
#include "render/image.hpp"

namespace probedeform::testing {
namespace {

using io::Column;

constexpr render::Rgb kWhite{255, 255, 255};
constexpr int kSide = 200;
// Eye at (0, -10, 0) looking at the origin, z up, fov 20: the origin lands on the panel's
// centre, at depth 10, and the world's x goes right, z up, at kFocal / 10 pixels per unit.
const std::string kCamera = "--camera 0,-10,0,0,0,0,0,0,1,20 --size 200x200";
const double kFocal = 0.5 * kSide / std::tan(10.0 * M_PI / 180.0);
constexpr double kSh0 = 0.28209479177387814;

struct Splat {
  Eigen::Vector3d sigma;   // standard deviations (scale = log sigma)
  Eigen::Quaterniond rot;  // not necessarily unit, as files hold them
  Eigen::Vector3d colour = Eigen::Vector3d(0.2, 0.6, 0.4);
  double opacity = 20.0;  // sigmoid: 1 - 2e-9
};

// One splat at the origin in the 3DGS layout, SH degree 1.
void write_splat(const fs::path& path, const Splat& s) {
  io::PlyFile file;
  auto& vertex = file.add_element("vertex", 1);
  const auto add = [&](const std::string& name, double value) {
    vertex.add_property(name, Column(std::vector<float>{static_cast<float>(value)}));
  };
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz"}) add(name, 0.0);
  for (int c = 0; c < 3; ++c) add("f_dc_" + std::to_string(c), (s.colour[c] - 0.5) / kSh0);
  for (int k = 0; k < 9; ++k) add("f_rest_" + std::to_string(k), 0.1 * (k + 1));
  add("opacity", s.opacity);
  for (int k = 0; k < 3; ++k) add("scale_" + std::to_string(k), std::log(s.sigma[k]));
  add("rot_0", s.rot.w());
  add("rot_1", s.rot.x());
  add("rot_2", s.rot.y());
  add("rot_3", s.rot.z());
  file.save(path);
}

// Σ = R diag(σ²) Rᵀ, then J Σ Jᵀ, projected: picture x = kFocal / 10 · world x, picture
// y = -kFocal / 10 · world z (the origin is on the axis, so no perspective term).
Eigen::Matrix2d projected(const Splat& s, const Eigen::Matrix3d& j = Eigen::Matrix3d::Identity()) {
  const Eigen::Matrix3d r = s.rot.normalized().toRotationMatrix();
  const Eigen::Matrix3d sigma = j * r * s.sigma.cwiseAbs2().asDiagonal() * r.transpose() * j.transpose();
  Eigen::Matrix<double, 2, 3> p;
  p << 1, 0, 0, 0, 0, -1;
  p *= kFocal / 10.0;
  return p * sigma * p.transpose();
}

struct Moments {
  int pixels = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
};

// The pixels that are not white in columns [x0, x0 + kSide), rows [y0, kSide), as points
// at their centres.
Moments moments_of(const render::Image& image, int x0, int y0 = 0) {
  Moments m;
  std::vector<Eigen::Vector2d> points;
  for (int y = y0; y < kSide; ++y) {
    for (int x = x0; x < x0 + kSide; ++x) {
      if (!(image.at(x, y) == kWhite)) points.emplace_back(x - x0 + 0.5, y + 0.5);
    }
  }
  m.pixels = static_cast<int>(points.size());
  for (const auto& p : points) m.mean += p / points.size();
  for (const auto& p : points) m.covariance += (p - m.mean) * (p - m.mean).transpose() / points.size();
  return m;
}

// The drawn ellipse's axes (square roots of the moments' eigenvalues) within 3% of the
// expected ones, its long axis within 1 degree of the expected direction, centred on the
// panel's centre.
void expect_ellipse(const Moments& drawn, const Eigen::Matrix2d& expected) {
  ASSERT_GT(drawn.pixels, 100);
  EXPECT_NEAR(drawn.mean.x(), 100.0, 0.3);
  EXPECT_NEAR(drawn.mean.y(), 100.0, 0.3);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> got(drawn.covariance), want(expected);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(std::sqrt(got.eigenvalues()[k]) / std::sqrt(want.eigenvalues()[k]), 1.0, 0.03) << k;
  }
  // The eigenvector of the larger eigenvalue, compared as a line (either sign).
  const double cosine = std::abs(got.eigenvectors().col(1).dot(want.eigenvectors().col(1)));
  EXPECT_GT(cosine, std::cos(M_PI / 180.0)) << got.eigenvectors() << "\nwant\n" << want.eigenvectors();
}

// A splat tilted about a skew axis, so that its projected ellipse is turned in the picture
// and all three of its axes reach the projection.
Splat tilted_splat() {
  Eigen::Quaterniond rot(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  rot.coeffs() *= 3.0;  // a file's rot need not be unit
  return {Eigen::Vector3d(0.35, 0.12, 0.05), rot};
}

TEST(RenderSplats, OneSplatIsTheEllipseOfItsProjectedCovariance) {
  const fs::path dir = scratch("render_splat_ellipse");
  const Splat splat = tilted_splat();
  write_splat(dir / "one.ply", splat);
  const auto r = run("render " + (dir / "one.ply").string() + " " + kCamera + " -o " + (dir / "one.png").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const render::Image image = render::read_png(dir / "one.png");
  ASSERT_EQ(image.width(), kSide);
  const Eigen::Matrix2d expected = projected(splat);
  // The ellipse is elongated (axes about 40 and 14 pixels) and turned: a disc, or the
  // covariance unprojected, or drawn at 1σ or 3σ, fails.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> shape(expected);
  ASSERT_GT(shape.eigenvalues()[1], 4.0 * shape.eigenvalues()[0]);
  expect_ellipse(moments_of(image, 0), expected);
}

// A rig that stretches x twice (one probe below the picture, whose weight is 1 everywhere)
// and --compare-blends rest,lie: the rest panel shows Σ, the deformed one J Σ Jᵀ.
TEST(RenderSplats, ADeformedSplatIsTheEllipseOfJSigmaJTransposed) {
  const fs::path dir = scratch("render_splat_deformed");
  const Splat splat = tilted_splat();
  write_splat(dir / "one.ply", splat);
  write_text(dir / "rig.json",
             R"({"version": 1, "probes": [{"name": "p", "radius": 1000, "rest": {"position": [0, 0, -5]},)"
             R"( "pose": {"scale": [2, 1, 1]}}]})");
  const auto r = run("render " + (dir / "one.ply").string() + " --rig " + (dir / "rig.json").string() +
                         " --compare-blends rest,lie " + kCamera + " -o " + (dir / "two.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const render::Image image = render::read_png(dir / "two.png");
  ASSERT_EQ(image.width(), 2 * kSide);
  const int below_titles = 40;  // the ellipses reach no higher than row 55
  {
    SCOPED_TRACE("rest");
    expect_ellipse(moments_of(image, 0, below_titles), projected(splat));
  }
  {
    SCOPED_TRACE("lie");
    const Eigen::Matrix3d j = Eigen::Vector3d(2, 1, 1).asDiagonal();
    expect_ellipse(moments_of(image, kSide, below_titles), projected(splat, j));
  }
}

// Opaque (sigmoid(20)), the middle of the ellipse is the colour 0.28209479 f_dc + 0.5 (a
// channel above 1 clamped); at opacity 0 (sigmoid: ½), that colour half over the white.
TEST(RenderSplats, ColourFromFdcAndOpacityFromItsSigmoid) {
  const fs::path dir = scratch("render_splat_colour");
  for (const double opacity : {20.0, 0.0}) {
    SCOPED_TRACE(opacity);
    Splat splat{Eigen::Vector3d(0.3, 0.3, 0.3), Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.2, 0.6, 1.3),
                opacity};
    write_splat(dir / "one.ply", splat);
    const auto r =
        run("render " + (dir / "one.ply").string() + " " + kCamera + " -o " + (dir / "one.png").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const render::Rgb centre = render::read_png(dir / "one.png").at(100, 100);
    const double alpha = 1.0 / (1.0 + std::exp(-opacity));
    const auto expected = [&](double channel) {
      return alpha * 255.0 * std::min(channel, 1.0) + (1.0 - alpha) * 255.0;
    };
    EXPECT_NEAR(centre.r, expected(0.2), 1.0);
    EXPECT_NEAR(centre.g, expected(0.6), 1.0);
    EXPECT_NEAR(centre.b, expected(1.3), 1.0);
  }
}

// A splat draws at its own size: a point size means nothing for it.
TEST(RenderSplats, PointSizeIsRefused) {
  const fs::path dir = scratch("render_splat_point_size");
  write_splat(dir / "one.ply", tilted_splat());
  const auto r = run("render " + (dir / "one.ply").string() + " --point-size 3 -o " + (dir / "one.png").string(), dir);
  expect_one_error_line(r, "--point-size");
  expect_only(dir, 1);
}

// The rest panel of --compare-blends shows nothing deformed, so it has no ARAP energy.
TEST(RenderSplats, ARestPanelRefusesTheEnergy) {
  const fs::path dir = scratch("render_rest_energy");
  const auto r = run("render " + asset("pillar.ply") + " --rig " + asset("rigs/pillar_twist.json") +
                         " --arap --color energy --compare-blends rest,lie -o " + (dir / "out.png").string(),
                     dir);
  expect_one_error_line(r, "--compare-blends: rest");
  expect_only(dir, 0);
}

}  // namespace
}  // namespace probedeform::testing
