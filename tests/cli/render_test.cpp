// `render` (src/cli/render/command.cpp), run as a user would: deterministic bytes, known
// scenes on known pixels, the colour bar and its range, --compare-blends panels, and every
// bad option as one error line with no picture left behind.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli/cli_support.hpp"
#include "render/annotation.hpp"
#include "render/image.hpp"

namespace probedeform {
namespace {

using testing::asset;
using testing::expect_one_error_line;
using testing::expect_only;
using testing::read_file;
using testing::run;
using testing::scratch;
using testing::write_text;
namespace fs = std::filesystem;

constexpr render::Rgb kWhite{255, 255, 255};

// Looking along +y at the origin from 10 units away: the origin is the picture's centre.
const std::string kFrontCamera = "--camera 0,-10,0,0,0,0,0,0,1,";

int largest_channel_difference(render::Rgb a, render::Rgb b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

TEST(RenderCommand, TheSameCommandTwiceGivesTheSameBytes) {
  const fs::path dir = scratch("render_twice");
  const std::string args = asset("pillar.ply") + " --rig " + asset("rigs/pillar_twist.json") +
                           " --arap --iterations 2 --color energy --size 96x72 -o ";
  const auto first = run("render " + args + (dir / "a.png").string(), dir);
  const auto second = run("render " + args + (dir / "b.png").string(), dir);
  ASSERT_EQ(first.status, 0) << first.err;
  ASSERT_EQ(second.status, 0) << second.err;
  const std::string a = read_file(dir / "a.png");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, read_file(dir / "b.png"));
  const render::Image image = render::read_png(dir / "a.png");
  EXPECT_EQ(image.width(), 96);
  EXPECT_EQ(image.height(), 72);
}

// One point at the origin, seen head on: a splat of radius 3 around the picture's centre
// (32, 32), which is the corner shared by pixels 31 and 32. Every pixel it touches has its
// centre within 3 px of there (3.5 allows for an anti-aliased rim), and pixel (32, 32),
// whose centre is 0.7 px away, is covered.
TEST(RenderCommand, OneSplatLandsOnThePictureCentre) {
  const fs::path dir = scratch("render_splat");
  write_text(dir / "one.xyz", "0 0 0\n");
  const auto r = run("render " + (dir / "one.xyz").string() + " " + kFrontCamera +
                         "90 --size 64x64 --point-size 3 --background white -o " + (dir / "one.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const render::Image image = render::read_png(dir / "one.png");
  ASSERT_EQ(image.width(), 64);
  ASSERT_EQ(image.height(), 64);
  int touched = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      if (image.at(x, y) == kWhite) continue;
      ++touched;
      EXPECT_LE(std::hypot(x + 0.5 - 32.0, y + 0.5 - 32.0), 3.5) << "pixel " << x << ", " << y;
    }
  }
  EXPECT_NE(image.at(32, 32), kWhite);
  EXPECT_NE(image.at(31, 31), kWhite);  // the splat is centred, not pushed to one side
  // A disc of radius 3 covers about 28 pixels.
  EXPECT_GE(touched, 20);
}

// A triangle in the plane y = 0, corners (-1, -1), (1, -1), (0, 1.5) in (x, z), seen head
// on with a 20 degree field of view from 10 units: 32 / (10 tan 10°) = 18.1 px per unit.
// The origin (the picture's centre) is inside it; the picture's corners, and a pixel 1.2
// units to its left, are not.
TEST(RenderCommand, OneTriangleLandsOnItsPixels) {
  const fs::path dir = scratch("render_triangle");
  write_text(dir / "one.off", "OFF\n3 1 0\n-1 0 -1\n1 0 -1\n0 0 1.5\n3 0 1 2\n");
  const auto r = run("render " + (dir / "one.off").string() + " " + kFrontCamera +
                         "20 --size 64x64 --background white -o " + (dir / "one.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const render::Image image = render::read_png(dir / "one.png");
  EXPECT_NE(image.at(32, 32), kWhite);
  EXPECT_NE(image.at(32, 45), kWhite);  // z = -0.72, near the bottom edge's middle
  EXPECT_NE(image.at(32, 12), kWhite);  // z = +1.1, below the apex
  for (const auto& [x, y] : std::vector<std::array<int, 2>>{{0, 0}, {63, 0}, {0, 63}, {63, 63}, {10, 32}, {54, 32}}) {
    EXPECT_EQ(image.at(x, y), kWhite) << "pixel " << x << ", " << y;
  }
  // The apex (z = 1.5, 27 px above the centre) is inside the picture, the top row is not.
  for (int x = 0; x < 64; ++x) EXPECT_EQ(image.at(x, 0), kWhite) << x;
}

// Three points with a float attribute: the range line gives the data's [min, max] exactly
// (values that a float holds exactly, so the file cannot round them).
TEST(RenderCommand, ColourRangeIsTheDataRange) {
  const fs::path dir = scratch("render_range");
  write_text(dir / "three.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "property float temperature\nend_header\n0 0 0 0.25\n0.1 0 0 3.5\n0 0 0.1 -1.75\n");
  const auto r = run("render " + (dir / "three.ply").string() + " --color attribute:temperature --size 64x48 -o " +
                         (dir / "three.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("probedeform: render: color attribute:temperature in [-1.75, 3.5]\n"), std::string::npos)
      << r.err;
}

// The colour bar at the right edge runs from colour_map(0) at the bottom to colour_map(1)
// at the top. The scene is a splat at the centre, far from the right quarter of the
// picture, where only the bar (and its black labels) are drawn.
TEST(RenderCommand, ColourBarRunsFromTheBottomOfTheMapToItsTop) {
  const fs::path dir = scratch("render_bar");
  write_text(dir / "two.ply",
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
             "property float heat\nend_header\n0 0 0 0\n0.01 0 0 1\n");
  const auto r = run("render " + (dir / "two.ply").string() + " " + kFrontCamera +
                         "30 --point-size 3 --color attribute:heat --size 200x160 -o " + (dir / "two.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("in [0, 1]"), std::string::npos) << r.err;
  const render::Image image = render::read_png(dir / "two.png");
  // A pixel is on the map when it is within 2 of one of 256 samples of it.
  std::vector<render::Rgb> samples;
  for (int k = 0; k <= 255; ++k) samples.push_back(render::colour_map(k / 255.0));
  auto on_map = [&](render::Rgb c) {
    return std::any_of(samples.begin(), samples.end(),
                       [&](render::Rgb s) { return largest_channel_difference(c, s) <= 2; });
  };
  int top = -1, bottom = -1;
  render::Rgb top_colour, bottom_colour;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = image.width() * 3 / 4; x < image.width(); ++x) {
      if (!on_map(image.at(x, y))) continue;
      if (top < 0) top = y, top_colour = image.at(x, y);
      if (y > bottom) bottom = y, bottom_colour = image.at(x, y);
    }
  }
  ASSERT_GE(top, 0) << "no colour bar in the right quarter";
  EXPECT_GT(bottom - top, image.height() / 4) << "the bar is too short";
  EXPECT_LE(largest_channel_difference(top_colour, render::colour_map(1.0)), 6);
  EXPECT_LE(largest_channel_difference(bottom_colour, render::colour_map(0.0)), 6);
}

// The tentacle's swirl with three blend modes: three panels of --size side by side.
TEST(RenderCommand, CompareBlendsMakesOnePanelPerMode) {
  const fs::path dir = scratch("render_compare");
  const auto r = run("render " + asset("tentacle.ply") + " --rig " + asset("rigs/tentacle_swirl.json") +
                         " --frame 48 --compare-blends lie,quat,linear --size 80x60 -o " + (dir / "swirl.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const render::Image image = render::read_png(dir / "swirl.png");
  EXPECT_EQ(image.width(), 240);
  EXPECT_EQ(image.height(), 60);
}

// Harmonic weights of the tentacle's tip: a partition of unity with the base, so the tip's
// weight ranges within [0, 1] and reaches both ends (each probe's nearest vertex holds it).
TEST(RenderCommand, HarmonicWeightOfAProbeSpansZeroToOne) {
  const fs::path dir = scratch("render_weights");
  const auto r = run("render " + asset("tentacle.ply") + " --rig " + asset("rigs/tentacle_swirl.json") +
                         " --weights harmonic --color weight:tip --size 64x48 -o " + (dir / "w.png").string(),
                     dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto at = r.err.find("probedeform: render: color weight:tip in [");
  ASSERT_NE(at, std::string::npos) << r.err;
  double low = -1, high = -1;
  ASSERT_EQ(std::sscanf(r.err.c_str() + at, "probedeform: render: color weight:tip in [%lf, %lf]", &low, &high), 2);
  EXPECT_NEAR(low, 0.0, 1e-9);
  EXPECT_NEAR(high, 1.0, 1e-9);
}

struct BadCase {
  std::string options;
  std::string subject;  // what the one error line names
};

// Each bad option is one error line naming it, exit 2, and no picture (nor a temporary).
TEST(RenderCommand, BadOptionsAreOneErrorLineAndNoPicture) {
  const std::string tentacle = asset("tentacle.ply"), rig = asset("rigs/tentacle_swirl.json");
  const std::vector<BadCase> cases = {
      {tentacle + " --camera 1,2,3,1,2,3,0,0,1,30", "--camera"},     // from == at
      {tentacle + " --camera 0,-5,0,0,0,0,0,0,1,0", "--camera"},     // fov 0
      {tentacle + " --camera 0,-5,0,0,0,0,0,0,1,190", "--camera"},   // fov beyond 180
      {tentacle + " --camera 0,-5,0,0,0,0,0,0,1,wide", "--camera"},  // not a number
      {tentacle + " --camera 0,-5,0,0,0,0,0,0,1", "--camera"},       // nine numbers
      {tentacle + " --camera 0,-5,0,0,0,0,0,0,1,30,1", "--camera"},  // eleven
      {tentacle + " --camera 0,-5,0,0,0,0,0,1,0,30", "--camera"},    // up along the view
      {tentacle + " --size 640", "--size"},
      {tentacle + " --size 8x480", "--size"},
      {tentacle + " --size 640x9000", "--size"},
      {tentacle + " --size 64xfoo", "--size"},
      {tentacle + " --background grey", "--background"},
      {tentacle + " --color rainbow", "--color"},
      {tentacle + " --rig " + rig + " --color weight:elbow", "elbow"},
      {tentacle + " --rig " + rig + " --color energy", "--color"},  // energy without --arap
      {tentacle + " --color attribute:heat", "heat"},               // no such attribute
      {tentacle + " --color weight:tip", "--color"},                // no rig
      {tentacle + " --rig " + rig + " --compare-blends lie,slerp", "--compare-blends"},
      {tentacle + " --point-size 0", "--point-size"},
      {tentacle + " --iterations 3", "--iterations"},                 // without --arap
      {asset("sphere.xyz") + " --rig " + rig + " --arap", "--arap"},  // points have no faces
  };
  for (const BadCase& bad : cases) {
    SCOPED_TRACE(bad.options);
    const fs::path dir = scratch("render_bad");
    const auto r = run("render " + bad.options + " -o " + (dir / "out.png").string(), dir);
    expect_one_error_line(r, bad.subject);
    expect_only(dir, 0);
  }
}

// The only check that the rig's probe list reaches the message: it names what exists.
TEST(RenderCommand, UnknownProbeListsTheRigsProbes) {
  const fs::path dir = scratch("render_probe");
  const auto r = run("render " + asset("tentacle.ply") + " --rig " + asset("rigs/tentacle_swirl.json") +
                         " --color weight:elbow -o " + (dir / "out.png").string(),
                     dir);
  expect_one_error_line(r, "(probes: base, tip)");
  expect_only(dir, 0);
}

// The gallery in assets/gallery is what scripts/make_gallery.sh draws, byte for byte:
// rendering depends on nothing but its input.
TEST(RenderCommand, TheCommittedGalleryIsTheScriptsOutput) {
  const fs::path dir = scratch("render_gallery");
  const fs::path root = fs::path(PROBEDEFORM_ASSETS).parent_path();
  const std::string command = "PROBEDEFORM=" + std::string(PROBEDEFORM_EXE) + " GALLERY=" + dir.string() + " bash " +
                              (root / "scripts/make_gallery.sh").string() + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::size_t pictures = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(PROBEDEFORM_ASSETS) / "gallery")) {
    ++pictures;
    EXPECT_EQ(read_file(dir / entry.path().filename()), read_file(entry.path())) << entry.path().filename();
  }
  EXPECT_EQ(pictures, 8u);
}

}  // namespace
}  // namespace probedeform
