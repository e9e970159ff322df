#include "render/image.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace probedeform::render {

static_assert(sizeof(Rgb) == 3, "a row of Rgb is a row of 8-bit RGB PNG samples");

namespace {

constexpr int kMaxSide = 16384;
// zlib's own default, named so that a libpng default change cannot change our bytes.
constexpr int kPngCompressionLevel = 6;

// libpng reports errors through a callback that must not return: it longjmps back to the
// setjmp in the function that drives libpng. Those functions hold only trivially
// destructible locals, and every C++ object they fill lives in their caller's frame.
struct PngErrors {
  char message[256] = "";
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
  std::snprintf(errors->message, sizeof errors->message, "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

void append_bytes(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<std::vector<std::byte>*>(png_get_io_ptr(png));
  const auto* begin = reinterpret_cast<const std::byte*>(data);
  out->insert(out->end(), begin, begin + size);
}

void flush_nothing(png_structp) {}

// Returns false (with errors.message set) if libpng failed.
bool encode_rows(png_structp png, png_infop info, const Image& image, std::vector<std::byte>* out) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, append_bytes, flush_nothing);
  png_set_compression_level(png, kPngCompressionLevel);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width()), static_cast<png_uint_32>(image.height()), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height(); ++y) {
    png_write_row(png, reinterpret_cast<png_const_bytep>(&image.at(0, y)));
  }
  png_write_end(png, nullptr);
  return true;
}

struct MemoryReader {
  const std::vector<unsigned char>* bytes;
  std::size_t offset = 0;
};

void read_bytes(png_structp png, png_bytep data, png_size_t size) {
  auto* reader = static_cast<MemoryReader*>(png_get_io_ptr(png));
  if (reader->bytes->size() - reader->offset < size) png_error(png, "file ends early");
  std::memcpy(data, reader->bytes->data() + reader->offset, size);
  reader->offset += size;
}

struct DecodedRows {
  png_uint_32 width = 0, height = 0;
  std::vector<unsigned char> samples;  // height rows of width * 3 bytes
};

// Any PNG, reduced to 8-bit RGB. Returns false (with errors.message set) if libpng failed.
bool decode_rows(png_structp png, png_infop info, MemoryReader* reader, DecodedRows* out) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, reader, read_bytes);
  png_read_info(png, info);
  out->width = png_get_image_width(png, info);
  out->height = png_get_image_height(png, info);
  const int colour_type = png_get_color_type(png, info);
  constexpr auto largest = static_cast<png_uint_32>(kMaxSide);
  if (out->width < 1 || out->height < 1 || out->width > largest || out->height > largest) {
    png_error(png, "image size out of range");
  }
  png_set_strip_16(png);
  png_set_packing(png);
  if (colour_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour_type == PNG_COLOR_TYPE_GRAY || colour_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS) != 0) png_set_tRNS_to_alpha(png);
  png_set_strip_alpha(png);  // RGBA (and transparency) read as its RGB
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != std::size_t{out->width} * 3) png_error(png, "unexpected row layout");
  out->samples.resize(std::size_t{out->width} * out->height * 3);
  for (int pass = 0; pass < passes; ++pass) {
    for (png_uint_32 y = 0; y < out->height; ++y) {
      png_read_row(png, out->samples.data() + std::size_t{y} * out->width * 3, nullptr);
    }
  }
  png_read_end(png, nullptr);
  return true;
}

}  // namespace

Image::Image(int width, int height, Rgb fill) : width_(width), height_(height) {
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide) {
    throw std::invalid_argument("image size " + std::to_string(width) + " x " + std::to_string(height) +
                                " is outside 1..16384");
  }
  pixels_.assign(static_cast<std::size_t>(width) * height, fill);
}

void Image::paste(const Image& other, int x, int y) {
  for (int j = 0; j < other.height(); ++j) {
    const int ty = y + j;
    if (ty < 0 || ty >= height_) continue;
    for (int i = 0; i < other.width(); ++i) {
      const int tx = x + i;
      if (tx >= 0 && tx < width_) at(tx, ty) = other.at(i, j);
    }
  }
}

std::vector<std::byte> encode_png(const Image& image) {
  PngErrors errors;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors, on_png_error, on_png_warning);
  if (png == nullptr) throw std::bad_alloc();
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    throw std::bad_alloc();
  }
  std::vector<std::byte> out;
  const bool ok = encode_rows(png, info, image, &out);
  png_destroy_write_struct(&png, &info);
  if (!ok) throw std::runtime_error(std::string("PNG encoding failed: ") + errors.message);
  return out;
}

void write_png(const Image& image, const std::filesystem::path& path) {
  const std::vector<std::byte> bytes = encode_png(image);
  write_file_atomically(path, [&](std::ostream& stream) {
    stream.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

Image read_png(const std::filesystem::path& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw IoError(path.string() + ": cannot open for reading");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
  if (stream.bad()) throw IoError(path.string() + ": read failed");
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) throw InputError(path.string() + ": not a PNG file");

  PngErrors errors;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, on_png_error, on_png_warning);
  if (png == nullptr) throw std::bad_alloc();
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::bad_alloc();
  }
  MemoryReader reader{&bytes};
  DecodedRows rows;
  const bool ok = decode_rows(png, info, &reader, &rows);
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw InputError(path.string() + ": bad PNG: " + errors.message);

  Image image(static_cast<int>(rows.width), static_cast<int>(rows.height), Rgb{});
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const unsigned char* s = rows.samples.data() + (static_cast<std::size_t>(y) * image.width() + x) * 3;
      image.at(x, y) = Rgb{s[0], s[1], s[2]};
    }
  }
  return image;
}

}  // namespace probedeform::render
