#pragma once
// What goes on a picture besides the scene: text (stb_easy_font's glyphs, Debian's
// libstb-dev), a colour map, and a colour bar with its range.
#include <string>
#include <string_view>

#include "render/image.hpp"

namespace probedeform::render {

// The colour of t in [0, 1] (clamped; NaN is grey) on a perceptually uniform map (viridis).
Rgb colour_map(double t);

// Text with its top-left corner at (x, y), `scale` pixels per glyph unit (stb_easy_font's
// glyphs are about 6 x 7 units), clipped to the image.
void draw_text(Image& image, int x, int y, std::string_view text, Rgb colour, int scale = 2);
// Width in pixels of draw_text's text.
int text_width(std::string_view text, int scale = 2);

// A vertical colour bar at the right edge: the map from `low` (bottom) to `high` (top),
// the two values printed beside it (%.3g) and `label` above it.
void draw_colour_bar(Image& image, double low, double high, const std::string& label, Rgb text_colour);

}  // namespace probedeform::render
