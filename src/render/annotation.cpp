#include "render/annotation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wcast-align"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

namespace probedeform::render {

namespace {

// Viridis (van der Walt and Smith, matplotlib) sampled at t = 0, 0.1, ..., 1; colour_map
// interpolates linearly between the samples.
constexpr std::array<Rgb, 11> kViridis = {{{68, 1, 84},
                                           {72, 36, 117},
                                           {65, 68, 135},
                                           {53, 95, 141},
                                           {42, 120, 142},
                                           {33, 145, 140},
                                           {34, 168, 132},
                                           {68, 191, 112},
                                           {122, 209, 81},
                                           {189, 223, 38},
                                           {253, 231, 37}}};

constexpr Rgb kNotANumberGrey{128, 128, 128};

std::uint8_t mix(std::uint8_t a, std::uint8_t b, double f) {
  return static_cast<std::uint8_t>(std::lround(a + (b - a) * f));
}

// stb_easy_font indexes its tables by character - 32: anything outside printable ASCII
// (and the newline it understands) is drawn as '?'.
std::string printable(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c != '\n' && (c < 32 || c > 126)) c = '?';
  }
  return out;
}

// stb_easy_font's vertices: x, y, z floats and 4 colour bytes; 4 per quad.
struct FontVertex {
  float x, y, z;
  unsigned char colour[4];
};
static_assert(sizeof(FontVertex) == 16);
// Room for each glyph's segments, one quad each (the most any glyph has is 11).
constexpr std::size_t kQuadsPerGlyph = 16;

// Glyph height in font units (stb_easy_font's line is 12 units, its capitals about 7).
constexpr int kGlyphHeight = 8;

std::string format_value(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

}  // namespace

Rgb colour_map(double t) {
  if (std::isnan(t)) return kNotANumberGrey;
  const double s = std::clamp(t, 0.0, 1.0) * static_cast<double>(kViridis.size() - 1);
  const auto k = std::min(static_cast<std::size_t>(s), kViridis.size() - 2);
  const double f = s - static_cast<double>(k);
  const Rgb& a = kViridis[k];
  const Rgb& b = kViridis[k + 1];
  return {mix(a.r, b.r, f), mix(a.g, b.g, f), mix(a.b, b.b, f)};
}

void draw_text(Image& image, int x, int y, std::string_view text, Rgb colour, int scale) {
  std::string chars = printable(text);
  if (chars.empty() || scale < 1) return;
  std::vector<FontVertex> vertices(chars.size() * kQuadsPerGlyph * 4);
  const int quads = stb_easy_font_print(0.0f, 0.0f, chars.data(), nullptr, vertices.data(),
                                        static_cast<int>(vertices.size() * sizeof(FontVertex)));
  for (int q = 0; q < quads; ++q) {
    // Corners 0 and 2 of each quad are its top-left and bottom-right, at whole units.
    const FontVertex& top_left = vertices[static_cast<std::size_t>(q) * 4];
    const FontVertex& bottom_right = vertices[static_cast<std::size_t>(q) * 4 + 2];
    const int left = std::max(0, x + scale * static_cast<int>(std::lround(top_left.x)));
    const int top = std::max(0, y + scale * static_cast<int>(std::lround(top_left.y)));
    const int right = std::min(image.width(), x + scale * static_cast<int>(std::lround(bottom_right.x)));
    const int bottom = std::min(image.height(), y + scale * static_cast<int>(std::lround(bottom_right.y)));
    for (int j = top; j < bottom; ++j) {
      for (int i = left; i < right; ++i) image.at(i, j) = colour;
    }
  }
}

int text_width(std::string_view text, int scale) {
  std::string chars = printable(text);
  if (chars.empty()) return 0;
  return scale * stb_easy_font_width(chars.data());
}

// Layout: the bar is bar_width pixels wide and 60% of the picture high, centred
// vertically, `margin` pixels from the right edge; the values sit left of its top and
// bottom ends, the label right-aligned with the bar above it. Row r of the bar (from the
// top, of n) shows colour_map(1 - r / (n - 1)).
void draw_colour_bar(Image& image, double low, double high, const std::string& label, Rgb text_colour) {
  constexpr int bar_width = 16;
  constexpr int margin = 12;
  constexpr int gap = 4;
  constexpr int scale = 2;
  const int bar_height = std::max(1, static_cast<int>(std::lround(0.6 * image.height())));
  const int bar_left = image.width() - margin - bar_width;
  const int bar_top = (image.height() - bar_height) / 2;
  for (int r = 0; r < bar_height; ++r) {
    const int y = bar_top + r;
    if (y < 0 || y >= image.height()) continue;
    const double t = bar_height > 1 ? 1.0 - static_cast<double>(r) / (bar_height - 1) : 1.0;
    const Rgb colour = colour_map(t);
    for (int x = std::max(0, bar_left); x < std::min(image.width(), bar_left + bar_width); ++x) {
      image.at(x, y) = colour;
    }
  }
  const std::string high_text = format_value(high), low_text = format_value(low);
  const int text_height = kGlyphHeight * scale;
  draw_text(image, bar_left - gap - text_width(high_text, scale), bar_top, high_text, text_colour, scale);
  draw_text(image, bar_left - gap - text_width(low_text, scale), bar_top + bar_height - text_height, low_text,
            text_colour, scale);
  draw_text(image, bar_left + bar_width - text_width(label, scale), bar_top - gap - text_height, label, text_colour,
            scale);
}

}  // namespace probedeform::render
