// Colour map, text and colour bar (src/render/annotation.cpp).
#include "render/annotation.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace probedeform::render {
namespace {

constexpr Rgb black{0, 0, 0};
constexpr Rgb white{255, 255, 255};

double luminance(Rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

// Viridis' published end colours; in between it gets lighter all the way (that is what
// makes it readable in grey). Neighbours 1/255 apart may round to the same 8-bit colour,
// so luminance never falls there; 1/32 apart it strictly rises.
TEST(ColourMap, IsViridisFromDarkPurpleToYellow) {
  EXPECT_EQ(colour_map(0.0), (Rgb{68, 1, 84}));
  EXPECT_EQ(colour_map(1.0), (Rgb{253, 231, 37}));
  EXPECT_EQ(colour_map(-3.0), colour_map(0.0));
  EXPECT_EQ(colour_map(7.0), colour_map(1.0));
  EXPECT_EQ(colour_map(std::numeric_limits<double>::quiet_NaN()), (Rgb{128, 128, 128}));
  for (int k = 1; k <= 255; ++k) {
    EXPECT_GE(luminance(colour_map(k / 255.0)), luminance(colour_map((k - 1) / 255.0))) << k;
  }
  for (int k = 1; k <= 32; ++k) {
    EXPECT_GT(luminance(colour_map(k / 32.0)), luminance(colour_map((k - 1) / 32.0))) << k;
  }
}

TEST(DrawText, DrawsOnlyInsideItsWidth) {
  Image image(200, 40, black);
  const int x = 10, y = 5;
  draw_text(image, x, y, "Hello 1.5e-3", white);
  const int width = text_width("Hello 1.5e-3");
  EXPECT_GT(width, 0);
  EXPECT_EQ(text_width("Hello 1.5e-3", 3) * 2, width * 3);
  int drawn = 0;
  for (int j = 0; j < image.height(); ++j) {
    for (int i = 0; i < image.width(); ++i) {
      if (image.at(i, j) == black) continue;
      ++drawn;
      EXPECT_GE(i, x);
      EXPECT_LT(i, x + width);
      EXPECT_GE(j, y);
      EXPECT_LT(j, y + 24);  // stb_easy_font's line is 12 units
    }
  }
  EXPECT_GT(drawn, 50);
}

TEST(DrawText, IsClippedAndSurvivesOddCharacters) {
  Image image(20, 10, black);
  draw_text(image, -7, -3, "clipped\ttext \xff", white, 3);
  draw_text(image, 15, 8, "edge", white);
  SUCCEED();
}

// The bar's rows are the pixels in its column that are neither background nor text: its
// top row is colour_map(1), its bottom row colour_map(0), and it is about 60% high.
TEST(DrawColourBar, RunsFromHighAtTheTopToLowAtTheBottom) {
  Image image(300, 200, black);
  draw_colour_bar(image, -0.5, 2.25, "stretch", white);
  const int column = image.width() - 20;
  int top = -1, bottom = -1;
  for (int j = 0; j < image.height(); ++j) {
    const Rgb c = image.at(column, j);
    if (c == black || c == white) continue;
    if (top < 0) top = j;
    bottom = j;
  }
  ASSERT_GE(top, 0);
  EXPECT_EQ(image.at(column, top), colour_map(1.0));
  EXPECT_EQ(image.at(column, bottom), colour_map(0.0));
  EXPECT_NEAR(bottom - top + 1, 120, 2);
  // Text was drawn: the label above the bar and the values left of it.
  int text = 0;
  for (int j = 0; j < image.height(); ++j) {
    for (int i = 0; i < image.width(); ++i) text += image.at(i, j) == white ? 1 : 0;
  }
  EXPECT_GT(text, 100);
  // A picture too small for it is clipped, not overrun.
  Image tiny(8, 3, black);
  draw_colour_bar(tiny, 0, 1, "label", white);
}

}  // namespace
}  // namespace probedeform::render
