// Pictures and their PNG files (src/render/image.cpp).
#include "render/image.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "util/error.hpp"

namespace probedeform::render {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path folder = PROBEDEFORM_TEST_TMP;
  std::filesystem::create_directories(folder);
  return folder / name;
}

// Every pixel different, so a swapped channel, row or column shows.
Image gradient(int width, int height) {
  Image image(width, height, Rgb{});
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at(x, y) = Rgb{static_cast<std::uint8_t>(37 * x), static_cast<std::uint8_t>(53 * y),
                           static_cast<std::uint8_t>(x * y + 7)};
    }
  }
  return image;
}

bool same_pixels(const Image& a, const Image& b) {
  if (a.width() != b.width() || a.height() != b.height()) return false;
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      if (!(a.at(x, y) == b.at(x, y))) return false;
    }
  }
  return true;
}

TEST(Image, SizesOutside1To16384AreRejected) {
  EXPECT_THROW(Image(0, 5, Rgb{}), std::invalid_argument);
  EXPECT_THROW(Image(5, 16385, Rgb{}), std::invalid_argument);
  EXPECT_NO_THROW(Image(1, 1, Rgb{}));
}

// A 3 x 2 stamp pasted at (-1, 1) into a 4 x 2 image: its first column and second row
// fall outside; the two pixels left land at (0, 1) and (1, 1).
TEST(Image, PasteIsClippedToTheImage) {
  Image target(4, 2, Rgb{0, 0, 0});
  Image stamp(3, 2, Rgb{9, 9, 9});
  stamp.at(1, 0) = Rgb{1, 2, 3};
  target.paste(stamp, -1, 1);
  EXPECT_EQ(target.at(0, 1), (Rgb{1, 2, 3}));
  EXPECT_EQ(target.at(1, 1), (Rgb{9, 9, 9}));
  EXPECT_EQ(target.at(2, 1), (Rgb{0, 0, 0}));
  EXPECT_EQ(target.at(0, 0), (Rgb{0, 0, 0}));
}

TEST(Png, EncodingStartsWithThePngSignatureAndIsTheSameTwice) {
  const Image image = gradient(7, 5);
  const std::vector<std::byte> first = encode_png(image), second = encode_png(image);
  ASSERT_GT(first.size(), 8u);
  EXPECT_EQ(first[0], std::byte{0x89});
  EXPECT_EQ(static_cast<char>(first[1]), 'P');
  EXPECT_EQ(first, second);
}

TEST(Png, WriteThenReadGivesTheSamePixelsAndTheEncodedBytes) {
  const Image image = gradient(7, 5);
  const auto path = scratch("round_trip.png");
  write_png(image, path);
  EXPECT_TRUE(same_pixels(read_png(path), image));
  std::ifstream stream(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
  const std::vector<std::byte> encoded = encode_png(image);
  ASSERT_EQ(bytes.size(), encoded.size());
  EXPECT_EQ(0, std::memcmp(bytes.data(), encoded.data(), bytes.size()));
}

TEST(Png, ANonPngFileIsAnInputErrorNamingThePath) {
  const auto path = scratch("not_a.png");
  std::ofstream(path) << "hello, I am text\n";
  try {
    read_png(path);
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(std::string(error.what()).rfind(path.string() + ": ", 0), 0u) << error.what();
  }
}

// A PNG whose data stops half way: libpng's error comes back as an InputError.
TEST(Png, ATruncatedPngIsAnInputError) {
  const std::vector<std::byte> encoded = encode_png(gradient(40, 30));
  const auto path = scratch("truncated.png");
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(encoded.data()), static_cast<std::streamsize>(encoded.size() / 2));
  EXPECT_THROW(read_png(path), InputError);
}

// A missing folder is a wrong path (InputError, exit 2), not a fault of the environment.
TEST(Png, WritingIntoAMissingFolderIsAnInputErrorNamingThePath) {
  const auto path = scratch("no_such_folder") / "picture.png";
  try {
    write_png(gradient(2, 2), path);
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace probedeform::render
