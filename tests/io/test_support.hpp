#pragma once
// Helpers for the io tests: bytes built by hand in a chosen byte order, a scratch folder,
// a check that a call throws one exception type with given message pieces, and the
// byte-for-byte round trip of the text formats.
#include <gtest/gtest.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "util/error.hpp"

namespace probedeform::io::test_support {

// A byte string written value by value, independent of the machine's byte order, so the
// tests do not use the code under test to make their inputs.
class ByteBuilder {
 public:
  explicit ByteBuilder(bool big_endian = false) : big_endian_(big_endian) {}

  ByteBuilder& text(std::string_view text) {
    for (const char c : text) bytes_.push_back(static_cast<std::byte>(c));
    return *this;
  }

  template <class T>
  ByteBuilder& put(T value) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    // raw is in the machine's order; emit it in the requested one.
    const bool reverse = big_endian_ != (std::endian::native == std::endian::big);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      bytes_.push_back(static_cast<std::byte>(reverse ? raw[sizeof(T) - 1 - i] : raw[i]));
    }
    return *this;
  }

  const std::vector<std::byte>& bytes() const { return bytes_; }

 private:
  bool big_endian_;
  std::vector<std::byte> bytes_;
};

// Bit for bit equality, so that -0.0 differs from 0.0 and a NaN equals itself.
template <class T>
bool same_bits(T a, T b) {
  using Bits = std::conditional_t<sizeof(T) == 1, std::uint8_t,
                                  std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                                     std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  return std::bit_cast<Bits>(a) == std::bit_cast<Bits>(b);
}

inline std::vector<std::byte> to_bytes(std::string_view text) { return ByteBuilder().text(text).bytes(); }

inline std::string to_text(const std::vector<std::byte>& bytes) {
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

// A fresh folder under PROBEDEFORM_TEST_TMP for one test.
inline std::filesystem::path scratch_folder(const std::string& name) {
  const auto folder = std::filesystem::path(PROBEDEFORM_TEST_TMP) / name;
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

inline void write_file(const std::filesystem::path& path, const std::vector<std::byte>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline std::vector<std::byte> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> bytes(chars.size());
  std::memcpy(bytes.data(), chars.data(), chars.size());
  return bytes;
}

// The message of the `Exception` that `call` throws; fails the test on no throw or
// another type.
template <class Exception, class Call>
std::string message_of(Call&& call) {
  try {
    call();
  } catch (const Exception& error) {
    return error.what();
  } catch (const std::exception& error) {
    ADD_FAILURE() << "wrong exception type: " << error.what();
    return {};
  }
  ADD_FAILURE() << "no exception";
  return {};
}

// Checks that `message` is one line that contains every piece.
inline ::testing::AssertionResult contains_all(const std::string& message,
                                               std::initializer_list<std::string_view> pieces) {
  if (message.find('\n') != std::string::npos) {
    return ::testing::AssertionFailure() << "message has a line break: " << message;
  }
  for (const auto piece : pieces) {
    if (message.find(piece) == std::string::npos) {
      return ::testing::AssertionFailure() << "'" << piece << "' not in: " << message;
    }
  }
  return ::testing::AssertionSuccess();
}

// Writes `text` as `name` into a fresh scratch folder `folder`, loads it with File::load
// and checks the text formats' promise (io/obj.hpp, io/off.hpp): an untouched file
// serializes, and saves, byte for byte. Returns the loaded file for further checks.
template <class File>
File load_and_expect_saved_unchanged(const std::string& folder, const std::string& name, const std::string& text) {
  const auto path = scratch_folder(folder) / name;
  write_file(path, to_bytes(text));
  File file = File::load(path);
  EXPECT_EQ(file.serialize(), text);
  const auto saved = path.parent_path() / ("saved_" + name);
  file.save(saved);
  EXPECT_EQ(to_text(read_file(saved)), text);
  return file;
}

// The IoError message of File::load on `name`, missing from a fresh scratch folder `folder`.
template <class File>
std::string missing_file_message(const std::string& folder, const std::string& name) {
  const auto path = scratch_folder(folder) / name;
  return message_of<IoError>([&] { (void)File::load(path); });
}

}  // namespace probedeform::io::test_support
