// The software rasteriser (src/render/rasteriser.cpp). One known scene throughout: eye at
// (0, -10, 0) looking at the origin, z up, fov 90, 100 x 100 pixels. Points on the plane
// y = 0 are at depth 10 and land at (50 + 5 x, 50 - 5 z): 5 pixels per unit.
#include "render/rasteriser.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace probedeform::render {
namespace {

constexpr Rgb black{0, 0, 0};
constexpr Rgb white{255, 255, 255};
constexpr Rgb red{200, 0, 0};
constexpr Rgb blue{0, 0, 200};

Rasteriser known_scene() {
  return Rasteriser(Camera{Vec3(0, -10, 0), Vec3::Zero(), Vec3::UnitZ(), 90.0}, 100, 100, black);
}

int count_not(const Image& image, Rgb background) {
  int count = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) count += image.at(x, y) == background ? 0 : 1;
  }
  return count;
}

// Radius 3 around (50, 50): pixel centres sit at half-integer offsets (±0.5, ±1.5, ±2.5)
// from it. Per quadrant the offsets with dx² + dy² <= 9 are (.5,.5) (.5,1.5) (1.5,.5)
// (.5,2.5) (2.5,.5) (1.5,1.5) (1.5,2.5) (2.5,1.5): 8, and (2.5, 2.5) is out (12.5). 4 x 8 = 32.
TEST(Rasteriser, ASplatCoversThePixelCentresWithinItsRadius) {
  Rasteriser r = known_scene();
  r.splat(Vec3::Zero(), 3.0, white);
  const Image& image = r.image();
  EXPECT_EQ(count_not(image, black), 32);
  for (int y = 0; y < 100; ++y) {
    for (int x = 0; x < 100; ++x) {
      const double dx = x + 0.5 - 50, dy = y + 0.5 - 50;
      EXPECT_EQ(image.at(x, y) != black, dx * dx + dy * dy <= 9.0) << x << ", " << y;
    }
  }
  // Shaded like a ball: the four middle pixels are brighter than the rim, none is darker
  // than the ambient quarter.
  EXPECT_GT(image.at(50, 50).r, image.at(52, 50).r);
  EXPECT_GE(image.at(52, 50).r, 64);
  EXPECT_EQ(image.at(49, 49), image.at(50, 50));  // symmetric about (50, 50)
}

// World corners (-4.05, 0, 4.05), (4.1, 0, 4.05), (-4.05, 0, -4.1) land at (29.75, 29.75),
// (70.5, 29.75), (29.75, 70.5): a right triangle with legs x >= 29.75, y >= 29.75 and
// hypotenuse x + y <= 100.25. Pixel (i, j) is in when i, j >= 30 and i + j + 1 <= 100.25,
// that is a = i - 30, b = j - 30 >= 0 with a + b <= 39: 40 + 39 + ... + 1 = 820 pixels. No
// centre is within 0.25 pixels of an edge, so rounding cannot move one.
TEST(Rasteriser, ATriangleCoversThePixelCentresInsideIt) {
  Rasteriser r = known_scene();
  r.triangle(Vec3(-4.05, 0, 4.05), Vec3(4.1, 0, 4.05), Vec3(-4.05, 0, -4.1), red, red, red);
  const Image& image = r.image();
  EXPECT_EQ(count_not(image, black), 820);
  EXPECT_NE(image.at(30, 30), black);
  EXPECT_NE(image.at(69, 30), black);  // centre (69.5, 30.5): sum 100
  EXPECT_NE(image.at(30, 69), black);
  EXPECT_EQ(image.at(70, 30), black);  // centre (70.5, 30.5): past the hypotenuse
  EXPECT_EQ(image.at(29, 50), black);  // left of the vertical leg
  EXPECT_EQ(image.at(50, 29), black);  // above the horizontal leg
  EXPECT_EQ(image.at(60, 45), black);  // 106 > 100.25
}

// Two triangles sharing an edge through pixel centres: the fill rule gives each centre on
// it to exactly one of them, so together they cover the square once, with no gap.
TEST(Rasteriser, TrianglesSharingAnEdgeCoverEachPixelOnce) {
  // The square x, z in [-4, 4] lands on [30, 70]²; its diagonal passes through centres.
  const Vec3 a(-4, 0, 4), b(4, 0, 4), c(4, 0, -4), d(-4, 0, -4);
  Rasteriser one = known_scene(), both = known_scene();
  one.triangle(a, b, c, white, white, white);
  const int first = count_not(one.image(), black);
  one.triangle(a, c, d, white, white, white);
  both.triangle(a, c, d, white, white, white);
  const int second = count_not(both.image(), black);
  EXPECT_EQ(first + second, count_not(one.image(), black));
  EXPECT_GT(first, 700);
  EXPECT_GT(second, 700);
}

// Red at y = -2 (depth 8) and blue at y = 2 (depth 12) both cover the centre; red wins
// whichever is drawn first.
TEST(Rasteriser, TheNearerTriangleHidesTheFartherInEitherOrder) {
  const auto draw = [](Rasteriser& r, double y, Rgb colour) {
    r.triangle(Vec3(-3, y, -3), Vec3(6, y, -3), Vec3(-3, y, 6), colour, colour, colour);
  };
  Rasteriser near_first = known_scene(), far_first = known_scene();
  draw(near_first, -2, red);
  draw(near_first, 2, blue);
  draw(far_first, 2, blue);
  draw(far_first, -2, red);
  EXPECT_EQ(near_first.image().at(50, 50), red);
  EXPECT_EQ(far_first.image().at(50, 50), red);
  // At the same depth, the first drawn stays.
  Rasteriser tie = known_scene();
  draw(tie, 0, blue);
  draw(tie, 0, red);
  EXPECT_EQ(tie.image().at(50, 50), blue);
}

// colour * (0.25 + 0.75 |n·v|). Both triangles have their centroid at the origin, so v is
// the view direction (0, 1, 0). Facing the eye: |n·v| = 1, 200 stays 200. Turned 60 degrees
// about z: |n·v| = cos 60° = 0.5, 200 (0.25 + 0.375) = 125.
TEST(Rasteriser, ShadingFollowsTheAngleToTheEye) {
  const auto draw = [](double angle) {
    Rasteriser r = known_scene();
    const double c = std::cos(angle), s = std::sin(angle);
    const auto turned = [&](double x, double z) { return Vec3(c * x, s * x, z); };
    r.triangle(turned(-3, -3), turned(6, -3), turned(-3, 6), red, red, red);
    return r.image().at(50, 50);
  };
  EXPECT_EQ(draw(0.0), (Rgb{200, 0, 0}));
  EXPECT_EQ(draw(std::numbers::pi / 3), (Rgb{125, 0, 0}));
}

// A segment 2 pixels wide along z = 0 over a triangle in the same plane: shown though it
// is at the very same depth. Rows 49 and 50 (centres 0.5 from the line y = 50) are in,
// rows 48 and 51 (1.5 away) are out. Behind the triangle, it is hidden.
TEST(Rasteriser, ASegmentShowsOnASurfaceButNotBehindIt) {
  Rasteriser on = known_scene();
  on.triangle(Vec3(-3, 0, -3), Vec3(6, 0, -3), Vec3(-3, 0, 6), red, red, red);
  on.segment(Vec3(-2, 0, 0), Vec3(2, 0, 0), 2.0, white);
  EXPECT_EQ(on.image().at(50, 49), white);
  EXPECT_EQ(on.image().at(50, 50), white);
  EXPECT_EQ(on.image().at(50, 48), red);
  EXPECT_EQ(on.image().at(50, 51), red);
  // The ends are round: x = 2 lands at 60; centre (60.5, 50.5) is 0.71 from it (in),
  // (61.5, 50.5) is 1.58 away (out).
  EXPECT_EQ(on.image().at(60, 50), white);
  EXPECT_EQ(on.image().at(61, 50), red);
  Rasteriser behind = known_scene();
  behind.triangle(Vec3(-3, 0, -3), Vec3(6, 0, -3), Vec3(-3, 0, 6), red, red, red);
  behind.segment(Vec3(-2, 3, 0), Vec3(2, 3, 0), 2.0, white);
  EXPECT_EQ(behind.image().at(50, 50), red);
}

// Σ = diag(1, 9, 0.16) at the origin: the known scene's 5 px per unit make Σ₂ =
// diag(25, 4) plus the blur, and y (the view axis) does not reach the picture. The pixel
// centres inside are exactly those with x²/Σ₂ₓₓ + y²/Σ₂ᵧᵧ <= 4. White at opacity ½ over
// black: 128 inside, the rim (white darkened) half over black.
TEST(Rasteriser, AGaussianCoversTheEllipseOfItsProjectedCovarianceAtTwoSigma) {
  Rasteriser r = known_scene();
  r.gaussian(Vec3::Zero(), Vec3(1.0, 9.0, 0.16).asDiagonal(), white, 0.5);
  const Image& image = r.image();
  const double sxx = 25.0 + kGaussianBlur, syy = 4.0 + kGaussianBlur;
  int inside = 0;
  for (int y = 0; y < 100; ++y) {
    for (int x = 0; x < 100; ++x) {
      const double dx = x + 0.5 - 50, dy = y + 0.5 - 50;
      const bool in = dx * dx / sxx + dy * dy / syy <= 4.0;
      inside += in ? 1 : 0;
      EXPECT_EQ(image.at(x, y) != black, in) << x << ", " << y;
    }
  }
  EXPECT_GT(inside, 100);  // about π · 10 · 4.1
  EXPECT_EQ(image.at(50, 50), (Rgb{128, 128, 128}));
  const int rim = static_cast<int>(std::lround(0.5 * std::lround(255 * kGaussianRimShade)));
  EXPECT_EQ(image.at(59, 50).r, rim);  // the last pixel in along x: centre 9.5 of 10.05 out
}

// Blended in drawing order over what is there, and hidden behind a nearer surface.
TEST(Rasteriser, AGaussianBlendsOverWhatIsDrawnAndHidesBehindASurface) {
  const Mat3 sigma = Vec3(1.0, 1.0, 1.0).asDiagonal();
  Rasteriser over = known_scene();
  over.gaussian(Vec3(0, 1, 0), sigma, red, 1.0);
  over.gaussian(Vec3(0, -1, 0), sigma, blue, 0.5);
  EXPECT_EQ(over.image().at(50, 50), (Rgb{100, 0, 100}));
  Rasteriser behind = known_scene();
  behind.triangle(Vec3(-3, 0, -3), Vec3(6, 0, -3), Vec3(-3, 0, 6), red, red, red);
  behind.gaussian(Vec3(0, 3, 0), sigma, white, 1.0);
  EXPECT_EQ(behind.image().at(50, 50), red);
}

TEST(Rasteriser, TheSameSceneGivesTheSamePixels) {
  const auto draw = [] {
    Rasteriser r = known_scene();
    r.triangle(Vec3(-3, 1, -3), Vec3(6, -1, -3), Vec3(-3, 0.5, 6), red, white, blue);
    r.splat(Vec3(1, -1, 1), 4.5, white);
    r.segment(Vec3(-5, 0, -5), Vec3(5, 0, 5), 1.5, blue);
    r.gaussian(Vec3(-1, -2, 0.5), Mat3{{0.5, 0.2, 0.1}, {0.2, 0.3, 0.0}, {0.1, 0.0, 0.2}}, red, 0.7);
    return encode_png(r.image());
  };
  EXPECT_EQ(draw(), draw());
}

}  // namespace
}  // namespace probedeform::render
