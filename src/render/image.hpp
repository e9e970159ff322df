#pragma once
// An 8-bit RGB picture, row-major from the top-left pixel, and its PNG file (libpng).
// PNG bytes depend on the pixels alone (no time or text chunks), so rendering the same
// scene twice gives the same file.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace probedeform::render {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

class Image {
 public:
  // Throws std::invalid_argument unless 1 <= width, height <= 16384.
  Image(int width, int height, Rgb fill);

  int width() const { return width_; }
  int height() const { return height_; }
  Rgb& at(int x, int y) { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  const Rgb& at(int x, int y) const { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  // Copies `other` with its top-left corner at (x, y), clipped to this image.
  void paste(const Image& other, int x, int y);

 private:
  int width_, height_;
  std::vector<Rgb> pixels_;
};

// The PNG encoding (8-bit RGB, no interlace, default compression).
std::vector<std::byte> encode_png(const Image& image);
// Writes encode_png(image) to `path` atomically. Throws IoError naming the path.
void write_png(const Image& image, const std::filesystem::path& path);
// Reads an 8-bit RGB or RGBA PNG (for tests; other PNG types are converted to 8-bit RGB).
// Throws InputError naming the path for a file that is not a valid PNG, IoError for one
// that cannot be read.
Image read_png(const std::filesystem::path& path);

}  // namespace probedeform::render
