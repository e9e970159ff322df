#include "io/ply.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <compare>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unordered_set>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "io/bulk_write.hpp"
#include "io/byte_order.hpp"
#include "io/index_range.hpp"
#include "io/mapped_file.hpp"
#include "io/message.hpp"
#include "io/text_number.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/parallel_indices.hpp"

namespace probedeform::io {

namespace detail {

// An element's rows of fixed size: count * row_size bytes in the machine's byte order,
// never zero-filled by us (the kernel's fresh pages are all the filling they get). Large
// buffers are advised to be transparent huge pages (one fault per 2 MiB), and start at the
// address modulo 4 KiB that their place in the file has where that keeps their values
// aligned (`alignment`: their largest type's size): written back at that place, they go
// to the disk directly (io/bulk_write.hpp).
struct PlyRows {
  PlyRows(std::size_t rows, std::size_t size, std::size_t offset, std::size_t largest_type)
      : count(rows), row_size(size), bytes(rows * size), file_offset(offset), alignment(largest_type) {
    constexpr std::size_t kHugePage = std::size_t{2} << 20;
    if (bytes == 0) return;
    if (bytes < kHugePage) {
      memory = static_cast<std::byte*>(std::malloc(bytes));
      start = memory;
    } else {
      const std::size_t phase = file_offset % alignment == 0 ? file_offset % kDirectBlock : 0;
      const std::size_t rounded = (bytes + phase + kHugePage - 1) / kHugePage * kHugePage;
      memory = static_cast<std::byte*>(std::aligned_alloc(kHugePage, rounded));
      if (memory != nullptr) ::madvise(memory, rounded, MADV_HUGEPAGE);
      start = memory + phase;
    }
    if (memory == nullptr) throw std::bad_alloc();
  }
  PlyRows(const PlyRows& other) : PlyRows(other.count, other.row_size, other.file_offset, other.alignment) {
    if (bytes != 0) std::memcpy(start, other.start, bytes);
  }
  PlyRows& operator=(const PlyRows&) = delete;
  ~PlyRows() { std::free(memory); }

  std::byte* data() const { return start; }
  std::span<const std::byte> all() const { return {start, bytes}; }

  const std::size_t count;
  const std::size_t row_size;
  const std::size_t bytes;
  const std::size_t file_offset;  // where the rows were read from
  const std::size_t alignment;
  std::mutex gathering;  // the first values() of a property in these rows

 private:
  std::byte* memory = nullptr;
  std::byte* start = nullptr;
};

}  // namespace detail

namespace {

using detail::fail;
using detail::fail_at_line;
using detail::load_scalar;
using detail::quote;
using detail::store_scalar;

constexpr std::string_view whitespace = " \t\r\n\v\f";

// One of `whitespace`; a plain comparison, since the ASCII reader asks for every byte.
constexpr bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

bool is_valid_name(std::string_view name) {
  return !name.empty() && name.find_first_of(whitespace) == std::string_view::npos;
}

// The largest list length a count of type `type` can state.
std::uint64_t max_list_length(ScalarType type) {
  return visit_scalar_type(type, [](auto tag) -> std::uint64_t {
    using T = decltype(tag);
    if constexpr (std::is_floating_point_v<T>) {
      return 0;
    } else {
      return static_cast<std::uint64_t>(std::numeric_limits<T>::max());
    }
  });
}

// Rows of fixed size are read and written a block of about this many bytes at a time, every
// column of the block while its rows are in L2. Column by column over a whole element, each
// column took every row's cache line from memory again: 62 float columns of 1M rows read in
// 0.40-0.50 s and serialised in 0.27-0.30 s here, 0.22-0.32 s and 0.18-0.23 s in blocks.
constexpr std::size_t kBlockBytes = std::size_t{1} << 18;

// load() reads the header from the file's first bytes, up to this many (more goes through
// the mapping); then binary rows of fixed size are read straight into their buffers, with
// no mapping of the data: mapping a 744 MB file and copying out of it took 0.8-3 s here,
// reading it into the same fresh memory 0.25-0.33 s (every page of a mapping is a page
// table entry to set up and take down; a buffer of huge pages has one per 2 MiB).
constexpr std::size_t kHeaderLimit = std::size_t{1} << 20;

// Rows of at least kParallelRead bytes are read on every core at once, in pieces of
// kReadPiece at addresses that are multiples of it (each huge page faulted by one thread):
// the first touch of fresh memory (the kernel zeroing it, and on a virtual machine the host
// backing it) costs more than the copy from the page cache, and each core pays it for its
// own pieces.
constexpr std::size_t kParallelRead = std::size_t{16} << 20;
constexpr std::size_t kReadPiece = std::size_t{4} << 20;

bool needs_swap(PlyEncoding encoding) {
  const bool big = encoding == PlyEncoding::BinaryBigEndian;
  return big != (std::endian::native == std::endian::big);
}

// ---------------------------------------------------------------------------------------
// Header

struct HeaderProperty {
  std::string name;
  ScalarType type = ScalarType::Float32;
  bool is_list = false;
  ScalarType count_type = ScalarType::UInt8;
};

struct HeaderElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<HeaderProperty> properties;
};

struct Header {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyComment> comments;
  std::vector<HeaderElement> elements;
  std::size_t size = 0;   // bytes, through end_header's line break
  std::size_t lines = 0;  // header lines; ASCII data starts on line lines + 1
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t position = 0;
  while (true) {
    position = line.find_first_not_of(whitespace, position);
    if (position == std::string_view::npos) break;
    const std::size_t end = std::min(line.find_first_of(whitespace, position), line.size());
    words.push_back(line.substr(position, end - position));
    position = end;
  }
  return words;
}

ScalarType parse_type_word(std::string_view word, std::string_view source, std::size_t line) {
  const auto type = parse_scalar_type(word);
  if (!type) fail_at_line(source, line, "unknown property type " + quote(word));
  return *type;
}

Header parse_header(std::string_view text, std::string_view source) {
  Header header;
  bool have_format = false;
  // The names so far, for the duplicate checks: a header may have 10^5 of either.
  std::unordered_set<std::string> element_names;
  std::unordered_set<std::string> property_names;  // of the last element
  std::size_t position = 0;
  while (true) {
    if (position >= text.size()) {
      if (header.lines == 0) fail(source, "missing 'ply' magic: empty file");
      fail(source, "missing end_header: the header never ends");
    }
    const std::size_t line_break = text.find('\n', position);
    const std::size_t line_end = line_break == std::string_view::npos ? text.size() : line_break;
    std::string_view line = text.substr(position, line_end - position);
    position = line_break == std::string_view::npos ? text.size() : line_break + 1;
    // All trailing \r, so that a comment's text never ends in one (it would not survive
    // being written back).
    while (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t number = ++header.lines;

    if (number == 1) {
      if (line != "ply") fail(source, "missing 'ply' magic: not a PLY file");
      continue;
    }
    const auto words = split_words(line);
    if (words.empty()) continue;  // tolerated, though the format has no blank lines
    const std::string_view keyword = words[0];

    if (keyword == "comment" || keyword == "obj_info") {
      // The text after the keyword and one separator, exactly.
      const std::size_t start = static_cast<std::size_t>(keyword.data() - line.data()) + keyword.size();
      PlyComment comment;
      comment.kind = keyword == "comment" ? PlyComment::Kind::Comment : PlyComment::Kind::ObjInfo;
      comment.text = std::string(line.substr(std::min(start + 1, line.size())));
      header.comments.push_back(std::move(comment));
    } else if (keyword == "format") {
      if (have_format) fail_at_line(source, number, "a second format line");
      if (words.size() != 3) {
        fail_at_line(source, number,
                     "bad format line: expected 'format ascii|binary_little_endian|"
                     "binary_big_endian 1.0'");
      }
      if (words[1] == "ascii") {
        header.encoding = PlyEncoding::Ascii;
      } else if (words[1] == "binary_little_endian") {
        header.encoding = PlyEncoding::BinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        header.encoding = PlyEncoding::BinaryBigEndian;
      } else {
        fail_at_line(source, number, "bad format line: unknown encoding " + quote(words[1]));
      }
      if (words[2] != "1.0" && words[2] != "1") {
        fail_at_line(source, number, "bad format line: unsupported version " + quote(words[2]));
      }
      have_format = true;
    } else if (keyword == "element") {
      if (!have_format) fail_at_line(source, number, "element before the format line");
      if (words.size() != 3) {
        fail_at_line(source, number, "bad element line: expected 'element <name> <count>'");
      }
      HeaderElement element;
      element.name = std::string(words[1]);
      if (detail::parse_number(words[2], element.count) != detail::ParseStatus::Ok) {
        fail_at_line(source, number, "bad element count " + quote(words[2]) + " for element " + quote(words[1]));
      }
      if (!element_names.insert(element.name).second) {
        fail_at_line(source, number, "a second element named " + quote(element.name));
      }
      // A fresh set, not clear(), which costs the old set's bucket count for every element.
      if (!property_names.empty()) property_names = {};
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) fail_at_line(source, number, "property before any element");
      HeaderProperty property;
      if (words.size() >= 2 && words[1] == "list") {
        if (words.size() != 5) {
          fail_at_line(source, number, "bad list property: expected 'property list <count type> <type> <name>'");
        }
        property.is_list = true;
        property.count_type = parse_type_word(words[2], source, number);
        property.type = parse_type_word(words[3], source, number);
        property.name = std::string(words[4]);
        if (is_floating(property.count_type)) {
          fail_at_line(source, number, "list count type " + quote(words[2]) + " is not an integer type");
        }
      } else {
        if (words.size() != 3) {
          fail_at_line(source, number, "bad property line: expected 'property <type> <name>'");
        }
        property.type = parse_type_word(words[1], source, number);
        property.name = std::string(words[2]);
      }
      auto& element = header.elements.back();
      if (!property_names.insert(property.name).second) {
        fail_at_line(source, number,
                     "element " + quote(element.name) + " has a second property " + quote(property.name));
      }
      element.properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      if (words.size() != 1) fail_at_line(source, number, "text after end_header");
      if (!have_format) fail(source, "missing format line");
      header.size = position;
      return header;
    } else {
      fail_at_line(source, number, "unknown header keyword " + quote(keyword));
    }
  }
}

// The point-file requirement: a "vertex" element with scalar x, y, z.
void check_vertex_element(const Header& header, std::string_view source) {
  const auto vertex = std::find_if(header.elements.begin(), header.elements.end(),
                                   [](const auto& element) { return element.name == "vertex"; });
  if (vertex == header.elements.end()) fail(source, "no 'vertex' element");
  for (const std::string_view axis : {"x", "y", "z"}) {
    const auto property = std::find_if(vertex->properties.begin(), vertex->properties.end(),
                                       [&](const auto& candidate) { return candidate.name == axis; });
    if (property == vertex->properties.end()) {
      fail(source, "element 'vertex' has no property " + quote(axis));
    }
    if (property->is_list) {
      fail(source, "property " + quote(axis) + " of element 'vertex' is a list, not a coordinate");
    }
  }
}

// ---------------------------------------------------------------------------------------
// Binary data

// a * b, or the largest size_t if that overflows (then larger than any input).
std::size_t saturating_product(std::size_t a, std::size_t b) {
  std::size_t product = 0;
  if (__builtin_mul_overflow(a, b, &product)) return std::numeric_limits<std::size_t>::max();
  return product;
}

[[noreturn]] void fail_truncated(std::string_view source, const std::string& element, std::size_t needed,
                                 std::size_t available, const std::string& detail = {}) {
  std::string what = "truncated: element " + quote(element) + " needs ";
  if (needed == std::numeric_limits<std::size_t>::max()) {
    what += "more bytes than any file holds";
  } else {
    what += std::to_string(needed - available) + " bytes more";
  }
  fail(source, what + detail);
}

// An empty column of `type` with room for `count` values, its memory advised to be
// transparent huge pages before it is first touched: filling it faults once per 2 MiB
// instead of once per 4 KiB (a 3M-splat file's 62 float columns faulted 180,000 times).
Column reserved_column(ScalarType type, std::size_t count) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  return visit_scalar_type(type, [&](auto tag) {
    using T = decltype(tag);
    std::vector<T> values;
    values.reserve(count);
    const std::size_t bytes = count * sizeof(T);
    if (bytes >= 2 * kHugePage) {
      // The whole pages inside the allocation (advice only: where THP is off, 4 KiB pages).
      const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
      const auto begin = (reinterpret_cast<std::uintptr_t>(values.data()) + page - 1) / page * page;
      const auto end = (reinterpret_cast<std::uintptr_t>(values.data()) + bytes) / page * page;
      if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    }
    return Column(std::move(values));
  });
}

// One column of binary rows: the values `stride` bytes apart from `at`, in the file's byte
// order (swapped where Swap). A random-access iterator, so that a reserved column appends
// them (std::vector::insert) without first writing zeros over its memory.
template <class T, bool Swap>
struct StridedValues {
  using iterator_category = std::random_access_iterator_tag;
  using value_type = T;
  using difference_type = std::ptrdiff_t;
  using pointer = const T*;
  using reference = T;

  const std::byte* at = nullptr;
  std::size_t stride = 0;

  T operator*() const { return load_scalar<T>(at, Swap); }
  T operator[](difference_type n) const { return *(*this + n); }
  StridedValues& operator++() {
    at += stride;
    return *this;
  }
  StridedValues operator++(int) {
    StridedValues before = *this;
    at += stride;
    return before;
  }
  StridedValues& operator--() {
    at -= stride;
    return *this;
  }
  StridedValues operator--(int) {
    StridedValues before = *this;
    at -= stride;
    return before;
  }
  StridedValues& operator+=(difference_type n) {
    at += n * static_cast<difference_type>(stride);
    return *this;
  }
  StridedValues& operator-=(difference_type n) { return *this += -n; }
  friend StridedValues operator+(StridedValues i, difference_type n) { return i += n; }
  friend StridedValues operator+(difference_type n, StridedValues i) { return i += n; }
  friend StridedValues operator-(StridedValues i, difference_type n) { return i -= n; }
  friend difference_type operator-(const StridedValues& a, const StridedValues& b) {
    return (a.at - b.at) / static_cast<difference_type>(a.stride);
  }
  friend bool operator==(const StridedValues& a, const StridedValues& b) { return a.at == b.at; }
  friend auto operator<=>(const StridedValues& a, const StridedValues& b) { return a.at <=> b.at; }
};

// An element's rows of fixed size made by `fill` (which writes its bytes as the file has
// them, from file offset `offset`), turned into the machine's byte order where `swap`, and
// given to `element` with a property in them each.
template <class Fill>
void add_fixed_rows(const HeaderElement& header, PlyElement& element, std::size_t offset, bool swap, Fill&& fill) {
  std::size_t row_size = 0, largest = 1;
  for (const auto& property : header.properties) {
    row_size += scalar_size(property.type);
    largest = std::max(largest, scalar_size(property.type));
  }
  auto rows = std::make_shared<detail::PlyRows>(header.count, row_size, offset, largest);
  fill(rows->data(), rows->bytes);
  if (swap) {
    std::size_t at = 0;
    for (const auto& property : header.properties) {
      visit_scalar_type(property.type, [&](auto tag) {
        using T = decltype(tag);
        std::byte* value = rows->data() + at;
        for (std::size_t row = 0; row < header.count; ++row, value += row_size) {
          store_scalar(value, load_scalar<T>(value, true), false);
        }
      });
      at += scalar_size(property.type);
    }
  }
  std::vector<std::pair<std::string, ScalarType>> properties;
  properties.reserve(header.properties.size());
  for (const auto& property : header.properties) properties.emplace_back(property.name, property.type);
  element.add_rows(std::move(rows), properties);
}

class BinaryReader {
 public:
  // `data`: what follows the header, which is `data_offset` bytes long.
  BinaryReader(std::span<const std::byte> data, std::size_t data_offset, bool swap, std::string_view source)
      : data_(data), data_offset_(data_offset), swap_(swap), source_(source) {}

  void read_element(const HeaderElement& header, PlyFile& file) {
    auto& element = file.add_element(header.name, header.count);
    if (header.properties.empty()) return;
    const bool has_lists = std::any_of(header.properties.begin(), header.properties.end(),
                                       [](const auto& property) { return property.is_list; });
    if (has_lists) {
      read_rows(header, element);
    } else {
      read_fixed(header, element);
    }
  }

  std::size_t left() const { return data_.size() - position_; }

 private:
  // Rows of equal size: the whole element is checked once, then copied as it is (one
  // memcpy, then value by value into the machine's byte order where the file's differs)
  // into rows of its own, where every property stays until its column is asked for.
  void read_fixed(const HeaderElement& header, PlyElement& element) {
    std::size_t row_size = 0;
    for (const auto& property : header.properties) row_size += scalar_size(property.type);
    const std::size_t needed = saturating_product(header.count, row_size);
    if (needed > left()) fail_truncated(source_, header.name, needed, left());
    const std::byte* source = data_.data() + position_;
    add_fixed_rows(header, element, data_offset_ + position_, swap_, [&](std::byte* rows, std::size_t bytes) {
      if (bytes != 0) std::memcpy(rows, source, bytes);
    });
    position_ += needed;
  }

  // Rows with lists: walked one by one.
  void read_rows(const HeaderElement& header, PlyElement& element) {
    const std::size_t count = header.count;
    std::size_t min_row_size = 0;  // every list empty
    for (const auto& property : header.properties) {
      min_row_size += scalar_size(property.is_list ? property.count_type : property.type);
    }
    // The guard on allocations: `count` rows of at least min_row_size (>= 1) bytes.
    const std::size_t min_needed = saturating_product(count, min_row_size);
    if (min_needed > left()) fail_truncated(source_, header.name, min_needed, left());

    struct Target {
      Column values;
      std::vector<std::uint64_t> offsets;
    };
    std::vector<Target> targets;
    targets.reserve(header.properties.size());
    for (const auto& property : header.properties) {
      Target target{Column(property.type, property.is_list ? 0 : count), {}};
      if (property.is_list) {
        target.offsets.reserve(count + 1);
        target.offsets.push_back(0);
      }
      targets.push_back(std::move(target));
    }

    for (std::size_t row = 0; row < count; ++row) {
      for (std::size_t i = 0; i < header.properties.size(); ++i) {
        const auto& property = header.properties[i];
        auto& target = targets[i];
        if (!property.is_list) {
          require(scalar_size(property.type), header, row);
          target.values.visit([&](auto& values) {
            using T = typename std::remove_reference_t<decltype(values)>::value_type;
            values[row] = load_scalar<T>(data_.data() + position_, swap_);
          });
          position_ += scalar_size(property.type);
          continue;
        }
        require(scalar_size(property.count_type), header, row);
        const std::uint64_t length = read_count(property, header, row);
        const std::size_t value_size = scalar_size(property.type);
        require(saturating_product(length, value_size), header, row,
                ", for " + std::to_string(length) + " values of list " + quote(property.name));
        target.values.visit([&](auto& values) {
          using T = typename std::remove_reference_t<decltype(values)>::value_type;
          const std::size_t first = values.size();
          values.resize(first + length);
          const std::byte* source = data_.data() + position_;
          for (std::size_t k = 0; k < length; ++k) {
            values[first + k] = load_scalar<T>(source + k * sizeof(T), swap_);
          }
        });
        position_ += length * value_size;
        target.offsets.push_back(target.offsets.back() + length);
      }
    }

    for (std::size_t i = 0; i < header.properties.size(); ++i) {
      const auto& property = header.properties[i];
      if (property.is_list) {
        element.add_list_property(property.name, property.count_type, std::move(targets[i].offsets),
                                  std::move(targets[i].values));
      } else {
        element.add_property(property.name, std::move(targets[i].values));
      }
    }
  }

  void require(std::size_t bytes, const HeaderElement& header, std::size_t row, const std::string& what = {}) const {
    if (bytes > left()) {
      fail_truncated(source_, header.name, bytes, left(), " (row " + std::to_string(row) + what + ")");
    }
  }

  std::uint64_t read_count(const HeaderProperty& property, const HeaderElement& header, std::size_t row) {
    const std::byte* at = data_.data() + position_;
    position_ += scalar_size(property.count_type);
    return visit_scalar_type(property.count_type, [&](auto tag) -> std::uint64_t {
      using T = decltype(tag);
      if constexpr (std::is_floating_point_v<T>) {
        return 0;  // excluded by the header parser
      } else {
        const T count = load_scalar<T>(at, swap_);
        if constexpr (std::is_signed_v<T>) {
          if (count < 0) {
            fail(source_, "element " + quote(header.name) + " row " + std::to_string(row) + ": negative list count " +
                              std::to_string(count) + " for " + quote(property.name));
          }
        }
        return static_cast<std::uint64_t>(count);
      }
    });
  }

  std::span<const std::byte> data_;
  std::size_t data_offset_;
  std::size_t position_ = 0;
  bool swap_;
  std::string_view source_;
};

// ---------------------------------------------------------------------------------------
// ASCII data

class TextReader {
 public:
  TextReader(std::string_view text, std::size_t first_line, std::string_view source)
      : text_(text), line_(first_line), token_line_(first_line), source_(source) {}

  void read_element(const HeaderElement& header, PlyFile& file) {
    auto& element = file.add_element(header.name, header.count);
    const std::size_t width = header.properties.size();
    if (width == 0) return;
    const std::size_t count = header.count;
    // The guard on allocations: every value takes at least one character.
    if (saturating_product(count, width) > left()) {
      fail_at_line(source_, line_,
                   "truncated: element " + quote(header.name) + " declares " + std::to_string(count) + " rows of " +
                       std::to_string(width) + " values, more than the " + std::to_string(left()) +
                       " bytes of data left hold");
    }

    std::vector<Column> columns;
    std::vector<std::vector<std::uint64_t>> offsets(width);
    columns.reserve(width);
    for (std::size_t i = 0; i < width; ++i) {
      const auto& property = header.properties[i];
      columns.emplace_back(property.type, property.is_list ? 0 : count);
      if (property.is_list) {
        offsets[i].reserve(count + 1);
        offsets[i].push_back(0);
      }
    }

    for (std::size_t row = 0; row < count; ++row) {
      for (std::size_t i = 0; i < width; ++i) {
        const auto& property = header.properties[i];
        if (!property.is_list) {
          columns[i].visit([&](auto& values) {
            values[row] =
                next_value<typename std::remove_reference_t<decltype(values)>::value_type>(header, property, row);
          });
          continue;
        }
        const std::uint64_t length = next_count(header, property, row);
        columns[i].visit([&](auto& values) {
          using T = typename std::remove_reference_t<decltype(values)>::value_type;
          for (std::uint64_t k = 0; k < length; ++k) {
            values.push_back(next_value<T>(header, property, row));
          }
        });
        offsets[i].push_back(offsets[i].back() + length);
      }
    }

    for (std::size_t i = 0; i < width; ++i) {
      const auto& property = header.properties[i];
      if (property.is_list) {
        element.add_list_property(property.name, property.count_type, std::move(offsets[i]), std::move(columns[i]));
      } else {
        element.add_property(property.name, std::move(columns[i]));
      }
    }
  }

  // After the last element only whitespace may follow, and at least one character of it
  // after the last value: a value cut short ("1.25" to "1.2") would still read.
  void expect_end() {
    const auto token = next_token();
    if (!token.empty()) {
      fail_at_line(
          source_, line_,
          "data after the last element (" + quote(token) + "): the header's element counts do not match the data");
    }
    if (!text_.empty() && !is_space(text_.back())) {
      fail_at_line(source_, token_line_,
                   "the last value does not end with a line break: the file may have been cut short "
                   "(a complete file ends with one)");
    }
  }

 private:
  std::size_t left() const { return text_.size() - position_; }

  // The next whitespace-separated token, empty at the end; counts line breaks.
  std::string_view next_token() {
    while (position_ < text_.size()) {
      const char c = text_[position_];
      if (c == '\n') {
        ++line_;
      } else if (!is_space(c)) {
        break;
      }
      ++position_;
    }
    const std::size_t start = position_;
    while (position_ < text_.size() && !is_space(text_[position_])) {
      ++position_;
    }
    if (position_ > start) token_line_ = line_;
    return text_.substr(start, position_ - start);
  }

  std::string_view next_required(const HeaderElement& header, std::size_t row) {
    const auto token = next_token();
    if (token.empty()) {
      // The line of the last value, not the empty one after the final line break.
      fail_at_line(source_, token_line_,
                   "truncated: element " + quote(header.name) + " ends after " + std::to_string(row) + " of " +
                       std::to_string(header.count) + " rows");
    }
    return token;
  }

  static std::string where(const HeaderElement& header, const HeaderProperty& property) {
    return " (property " + quote(property.name) + " of element " + quote(header.name) + ")";
  }

  template <class T>
  T next_value(const HeaderElement& header, const HeaderProperty& property, std::size_t row) {
    const auto token = next_required(header, row);
    T value{};
    switch (detail::parse_number(token, value)) {
      case detail::ParseStatus::Ok:
        return value;
      case detail::ParseStatus::NotANumber:
        fail_at_line(source_, line_,
                     quote(token) + (std::is_floating_point_v<T> ? " is not a number" : " is not an integer") +
                         where(header, property));
      case detail::ParseStatus::OutOfRange:
        break;
    }
    fail_at_line(source_, line_,
                 quote(token) + " is out of range for " + std::string(scalar_type_name(scalar_type_of<T>())) +
                     where(header, property));
  }

  std::uint64_t next_count(const HeaderElement& header, const HeaderProperty& property, std::size_t row) {
    const std::int64_t length = visit_scalar_type(property.count_type, [&](auto tag) -> std::int64_t {
      using T = decltype(tag);
      if constexpr (std::is_floating_point_v<T>) {
        return 0;  // excluded by the header parser
      } else {
        return static_cast<std::int64_t>(next_value<T>(header, property, row));
      }
    });
    if (length < 0) {
      fail_at_line(source_, line_, "negative list count " + std::to_string(length) + where(header, property));
    }
    const auto size = static_cast<std::uint64_t>(length);
    // Each value takes a character and a separator (the last may end the file).
    if (size > left() / 2 + 1) {
      fail_at_line(
          source_, line_,
          "list count " + std::to_string(size) + " is more than the rest of the file holds" + where(header, property));
    }
    return size;
  }

  std::string_view text_;
  std::size_t position_ = 0;
  std::size_t line_;
  std::size_t token_line_;  // the line of the last token read
  std::string_view source_;
};

// ---------------------------------------------------------------------------------------
// Writing

void check_consistent(const PlyFile& file) {
  for (const auto& element : file.elements()) {
    for (const auto& property : element.properties()) {
      if (property.in_rows()) continue;  // a row of the element each
      const std::size_t expected = property.is_list() ? property.offsets().back() : element.count();
      if (property.values().size() != expected) {
        throw std::logic_error(file.source_name() + ": property '" + property.name() + "' of element '" +
                               element.name() + "' has " + std::to_string(property.values().size()) +
                               " values, expected " + std::to_string(expected));
      }
    }
  }
}

// The header as read while the structure gives the canonical header it gave then, else the
// canonical one.
const std::string& written_header(const std::string& canonical, const std::string& original,
                                  const std::string& original_canonical) {
  return !original.empty() && canonical == original_canonical ? original : canonical;
}

// Whether an element's properties are still its rows' in their order (each property's
// own place in the rows, every byte of a row covered): then the rows are the data as
// written, but for the properties gathered since (values()), which go over them.
bool rows_are_layout(const PlyElement& element) {
  const auto& rows = element.rows();
  if (rows == nullptr) return false;
  std::size_t offset = 0;
  for (const auto& property : element.properties()) {
    if (property.rows() != rows || property.row_offset() != offset) return false;
    offset += scalar_size(property.type());
  }
  return offset == rows->row_size;
}

bool all_in_rows(const PlyElement& element) {
  return std::all_of(element.properties().begin(), element.properties().end(),
                     [](const auto& property) { return property.in_rows(); });
}

// Rows [first, last) of an element without lists, each `row_size` bytes, into `target`.
void scatter_rows(const PlyElement& element, bool swap, std::size_t row_size, std::size_t first, std::size_t last,
                  std::byte* target) {
  // Rows as written, in the machine's byte order: copied whole, the gathered columns over them.
  const bool copy_rows = !swap && rows_are_layout(element);
  if (copy_rows) std::memcpy(target, element.rows()->data() + first * row_size, (last - first) * row_size);
  std::size_t offset = 0;
  for (const auto& property : element.properties()) {
    const std::size_t size = scalar_size(property.type());
    if (property.in_rows()) {
      if (!copy_rows) {
        const detail::PlyRows& rows = *property.rows();
        const std::byte* source = rows.data() + property.row_offset();
        visit_scalar_type(property.type(), [&](auto tag) {
          using T = decltype(tag);
          for (std::size_t row = first; row < last; ++row) {
            store_scalar(target + offset + (row - first) * row_size,
                         load_scalar<T>(source + row * rows.row_size, false), swap);
          }
        });
      }
      offset += size;
      continue;
    }
    property.values().visit([&](const auto& values) {
      const auto scatter = [&](auto swapped) {
        for (std::size_t row = first; row < last; ++row) {
          store_scalar(target + offset + (row - first) * row_size, values[row], swapped());
        }
      };
      if (swap) {
        scatter([] { return true; });
      } else {
        scatter([] { return false; });
      }
    });
    offset += size;
  }
}

bool has_lists(const PlyElement& element) {
  return std::any_of(element.properties().begin(), element.properties().end(),
                     [](const auto& property) { return property.is_list(); });
}

std::size_t fixed_row_size(const PlyElement& element) {
  std::size_t row_size = 0;
  for (const auto& property : element.properties()) row_size += scalar_size(property.type());
  return row_size;
}

void write_binary(const PlyElement& element, bool swap, std::vector<std::byte>& out) {
  const auto& properties = element.properties();
  if (properties.empty()) return;
  const std::size_t count = element.count();
  std::size_t total = 0;
  std::size_t row_size = 0;  // scalars and counts
  for (const auto& property : properties) {
    row_size += scalar_size(property.is_list() ? property.count_type() : property.type());
    if (property.is_list()) total += property.values().size() * scalar_size(property.type());
  }
  total += count * row_size;
  const std::size_t start = out.size();
  out.resize(start + total);
  std::byte* target = out.data() + start;

  if (!has_lists(element)) {
    const std::size_t block_rows = std::max<std::size_t>(1, kBlockBytes / row_size);
    for (std::size_t first = 0; first < count; first += block_rows) {
      const std::size_t last = std::min(count, first + block_rows);
      scatter_rows(element, swap, row_size, first, last, target + first * row_size);
    }
    return;
  }

  for (std::size_t row = 0; row < count; ++row) {
    for (const auto& property : properties) {
      if (!property.is_list()) {
        property.values().visit([&](const auto& values) { store_scalar(target, values[row], swap); });
        target += scalar_size(property.type());
        continue;
      }
      const std::uint64_t first = property.offsets()[row];
      const std::uint64_t length = property.offsets()[row + 1] - first;
      visit_scalar_type(property.count_type(), [&](auto tag) {
        // The length fits: PlyProperty checks every row against the count type.
        store_scalar(target, static_cast<decltype(tag)>(length), swap);
      });
      target += scalar_size(property.count_type());
      property.values().visit([&](const auto& values) {
        for (std::uint64_t k = 0; k < length; ++k) {
          store_scalar(target, values[first + k], swap);
          target += sizeof(values[0]);
        }
      });
    }
  }
}

template <class T>
void append_number(T value, std::string& out) {
  char buffer[detail::max_number_chars];
  out.append(buffer, detail::format_number(value, buffer));
}

void write_ascii(const PlyElement& element, std::string& out) {
  const auto& properties = element.properties();
  if (properties.empty()) return;  // such rows have no text; writing none keeps huge counts cheap
  for (std::size_t row = 0; row < element.count(); ++row) {
    bool first_value = true;
    const auto separate = [&] {
      if (!first_value) out.push_back(' ');
      first_value = false;
    };
    for (const auto& property : properties) {
      if (!property.is_list()) {
        separate();
        property.values().visit([&](const auto& values) { append_number(values[row], out); });
        continue;
      }
      const std::uint64_t first = property.offsets()[row];
      const std::uint64_t length = property.offsets()[row + 1] - first;
      separate();
      append_number(length, out);
      property.values().visit([&](const auto& values) {
        for (std::uint64_t k = 0; k < length; ++k) {
          out.push_back(' ');
          append_number(values[first + k], out);
        }
      });
    }
    out.push_back('\n');
  }
}

// The element and property lines of a canonical header: what fixes the ASCII data's
// tokens (comment lines, which come before them, do not).
std::string_view element_lines(std::string_view canonical_header) {
  const std::size_t at = canonical_header.find("\nelement ");
  return at == std::string_view::npos ? std::string_view{} : canonical_header.substr(at);
}

// The ASCII data text as read, `original`, brought up to date with `elements`, which have
// the elements, properties and types it was read into: a value whose bits are unchanged
// keeps its token (-0 stays -0, 0.44719999999999999 stays so written), a changed one is
// replaced by its shortest text, and every other byte is kept. False, with `out` as it
// was, where the text no longer fits (a list's length changed).
bool write_ascii_over(const std::deque<PlyElement>& elements, std::string_view original, std::string& out) {
  const std::size_t out_size = out.size();
  std::size_t position = 0;
  std::size_t copied = 0;  // original[0, copied) is in `out`
  const auto next_token = [&] {
    while (position < original.size() && is_space(original[position])) ++position;
    const std::size_t start = position;
    while (position < original.size() && !is_space(original[position])) ++position;
    return original.substr(start, position - start);
  };
  // Keeps the next token if it reads back to `value`'s bits, else writes `value` in its
  // place; false if there is no such token.
  const auto put = [&](auto value) {
    using T = decltype(value);
    const std::string_view token = next_token();
    T was{};
    if (token.empty() || detail::parse_number(token, was) != detail::ParseStatus::Ok) return false;
    if (std::memcmp(&was, &value, sizeof(T)) == 0) return true;
    const auto start = static_cast<std::size_t>(token.data() - original.data());
    out.append(original.substr(copied, start - copied));
    append_number(value, out);
    copied = start + token.size();
    return true;
  };
  const auto give_up = [&] {
    out.resize(out_size);
    return false;
  };
  for (const auto& element : elements) {
    const auto& properties = element.properties();
    for (std::size_t row = 0; !properties.empty() && row < element.count(); ++row) {
      for (const auto& property : properties) {
        bool ok = true;
        if (!property.is_list()) {
          property.values().visit([&](const auto& values) { ok = put(values[row]); });
          if (!ok) return give_up();
          continue;
        }
        const std::uint64_t first = property.offsets()[row];
        const std::uint64_t length = property.offsets()[row + 1] - first;
        std::uint64_t was = 0;
        if (detail::parse_number(next_token(), was) != detail::ParseStatus::Ok || was != length) return give_up();
        property.values().visit([&](const auto& values) {
          for (std::uint64_t k = 0; ok && k < length; ++k) ok = put(values[first + k]);
        });
        if (!ok) return give_up();
      }
    }
  }
  out.append(original.substr(copied));
  return true;
}

// The scalar vertex property `name` of a PlyFile (const or not), or InputError naming it.
template <class File>
auto& vertex_scalar(File& file, std::string_view name) {
  auto* vertex = file.find_element("vertex");
  auto* property = vertex == nullptr ? nullptr : vertex->find(name);
  if (property == nullptr) fail(file.source_name(), "no vertex attribute " + quote(name));
  if (property->is_list()) {
    fail(file.source_name(), "vertex attribute " + quote(name) + " is a list, not a scalar");
  }
  return *property;
}

// Calls f(T{}, address of row `begin`'s value, stride in bytes) for a scalar property in
// its rows (const or not), after checking that rows [begin, begin + count) exist.
template <class Property, class F>
void for_rows_range(Property& property, std::size_t begin, std::size_t count, F&& f) {
  const detail::PlyRows& rows = *property.rows();
  check_index_range(begin, count, rows.count, "PlyFile: points");
  std::byte* at = rows.data() + begin * rows.row_size + property.row_offset();
  visit_scalar_type(property.type(), [&](auto tag) { f(tag, at, rows.row_size); });
}

// The scalar vertex properties `names` (InputError for the first that is missing, as
// vertex_scalar), or nothing where one of them is no longer in its rows.
template <class File>
auto vec3_in_rows(File& file, const std::array<std::string, 3>& names) {
  using Property = std::remove_reference_t<decltype(vertex_scalar(file, names[0]))>;
  std::array<Property*, 3> axes{};
  for (std::size_t axis = 0; axis < 3; ++axis) axes[axis] = &vertex_scalar(file, names[axis]);
  const bool in_rows = std::all_of(axes.begin(), axes.end(), [](const Property* p) { return p->in_rows(); });
  return in_rows ? std::optional(axes) : std::nullopt;
}

// Calls f(axis, T{}, address of row `first`'s value, stride in bytes, first, last) for
// three scalar properties in their rows and each block [first, last) of rows [0, count)
// after `begin` (about kBlockBytes of rows, the three axes one after the other while the
// block is in cache), the blocks on every core. Axis by axis over a whole element, each
// axis took every row's cache line from memory again.
template <class Property, class F>
void for_vec3_rows(const std::array<Property*, 3>& axes, std::size_t begin, std::size_t count, F&& f) {
  for (const Property* axis : axes) check_index_range(begin, count, axis->rows()->count, "PlyFile: points");
  const std::size_t block = std::max<std::size_t>(1, kBlockBytes / axes[0]->rows()->row_size);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, count, block), [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t first = range.begin(); first < range.end(); first += block) {
          const std::size_t last = std::min(range.end(), first + block);
          for (std::size_t axis = 0; axis < 3; ++axis) {
            const detail::PlyRows& rows = *axes[axis]->rows();
            std::byte* at = rows.data() + (begin + first) * rows.row_size + axes[axis]->row_offset();
            visit_scalar_type(axes[axis]->type(), [&](auto tag) { f(axis, tag, at, rows.row_size, first, last); });
          }
        }
      });
}

// The face element's index list ("vertex_indices", or "vertex_index"), or null.
const PlyProperty* face_index_list(const PlyFile& file) {
  const auto* face = file.find_element("face");
  if (face == nullptr) return nullptr;
  for (const std::string_view name : {"vertex_indices", "vertex_index"}) {
    const auto* property = face->find(name);
    if (property != nullptr && property->is_list()) return property;
  }
  return nullptr;
}

// Removes the item `name` from `items` and from `positions` (each item's position by
// name), moving the later positions down; false if there is none.
template <class Item>
bool remove_named(std::deque<Item>& items, std::map<std::string, std::size_t, std::less<>>& positions,
                  std::string_view name) {
  const auto it = positions.find(name);
  if (it == positions.end()) return false;
  const std::size_t removed = it->second;
  items.erase(items.begin() + static_cast<std::ptrdiff_t>(removed));
  positions.erase(it);
  for (auto& [other, position] : positions) {
    if (position > removed) --position;
  }
  return true;
}

// Every face index names a vertex: a whole number in [0, vertex count).
void check_face_indices(const PlyFile& file) {
  const auto* list = face_index_list(file);
  if (list == nullptr) return;
  const std::size_t vertices = file.point_count();
  const auto offsets = list->offsets();
  list->values().visit([&](const auto& values) {
    for (std::size_t face = 0; face + 1 < offsets.size(); ++face) {
      for (std::uint64_t k = offsets[face]; k < offsets[face + 1]; ++k) {
        const double index = static_cast<double>(values[k]);
        // Negated, so that a NaN fails too.
        if (!(index >= 0 && index < static_cast<double>(vertices) && index == std::floor(index))) {
          std::string text;
          append_number(values[k], text);
          fail(file.source_name(), "face " + std::to_string(face) + " refers to vertex " + text + "; the file has " +
                                       std::to_string(vertices) + " vertices");
        }
      }
    }
  });
}

}  // namespace

std::string_view ply_encoding_name(PlyEncoding encoding) {
  switch (encoding) {
    case PlyEncoding::Ascii:
      return "ascii";
    case PlyEncoding::BinaryLittleEndian:
      return "binary_little_endian";
    case PlyEncoding::BinaryBigEndian:
      return "binary_big_endian";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------
// PlyProperty, PlyElement

PlyProperty::PlyProperty(std::string name, Column values) : name_(std::move(name)), values_(std::move(values)) {
  if (!is_valid_name(name_)) throw std::invalid_argument("PLY property name '" + name_ + "'");
}

PlyProperty::PlyProperty(std::string name, ScalarType count_type, std::vector<std::uint64_t> offsets, Column values)
    : name_(std::move(name)),
      values_(std::move(values)),
      is_list_(true),
      count_type_(count_type),
      offsets_(std::move(offsets)) {
  const auto bad = [&](const std::string& what) {
    throw std::invalid_argument("PLY list property '" + name_ + "': " + what);
  };
  if (!is_valid_name(name_)) bad("bad name");
  if (is_floating(count_type_)) bad("the count type must be an integer type");
  if (offsets_.empty() || offsets_.front() != 0) bad("offsets must start at 0");
  if (offsets_.back() != values_.size()) bad("the last offset must be the number of values");
  const std::uint64_t longest = max_list_length(count_type_);
  for (std::size_t row = 0; row + 1 < offsets_.size(); ++row) {
    if (offsets_[row + 1] < offsets_[row]) bad("offsets must not decrease");
    if (offsets_[row + 1] - offsets_[row] > longest) {
      bad("row " + std::to_string(row) + " is too long for count type " + std::string(scalar_type_name(count_type_)));
    }
  }
}

PlyProperty::PlyProperty(std::string name, ScalarType type, std::shared_ptr<detail::PlyRows> rows, std::size_t offset)
    : name_(std::move(name)), values_(type, 0), rows_(std::move(rows)), row_offset_(offset), in_rows_(true) {
  if (!is_valid_name(name_)) throw std::invalid_argument("PLY property name '" + name_ + "'");
  if (rows_ == nullptr || offset + scalar_size(type) > rows_->row_size) {
    throw std::invalid_argument("PLY property '" + name_ + "': outside its rows");
  }
}

PlyProperty::PlyProperty(const PlyProperty& other)
    : name_(other.name_),
      values_(other.values_),
      is_list_(other.is_list_),
      count_type_(other.count_type_),
      offsets_(other.offsets_),
      rows_(other.rows_),
      row_offset_(other.row_offset_),
      in_rows_(other.in_rows()) {}

PlyProperty& PlyProperty::operator=(const PlyProperty& other) {
  if (this == &other) return *this;
  name_ = other.name_;
  values_ = other.values_;
  is_list_ = other.is_list_;
  count_type_ = other.count_type_;
  offsets_ = other.offsets_;
  rows_ = other.rows_;
  row_offset_ = other.row_offset_;
  in_rows_.store(other.in_rows(), std::memory_order_release);
  return *this;
}

PlyProperty::PlyProperty(PlyProperty&& other) noexcept
    : name_(std::move(other.name_)),
      values_(std::move(other.values_)),
      is_list_(other.is_list_),
      count_type_(other.count_type_),
      offsets_(std::move(other.offsets_)),
      rows_(std::move(other.rows_)),
      row_offset_(other.row_offset_),
      in_rows_(other.in_rows()) {}

PlyProperty& PlyProperty::operator=(PlyProperty&& other) noexcept {
  name_ = std::move(other.name_);
  values_ = std::move(other.values_);
  is_list_ = other.is_list_;
  count_type_ = other.count_type_;
  offsets_ = std::move(other.offsets_);
  rows_ = std::move(other.rows_);
  row_offset_ = other.row_offset_;
  in_rows_.store(other.in_rows(), std::memory_order_release);
  return *this;
}

void PlyProperty::gather() const {
  const std::lock_guard lock(rows_->gathering);
  if (!in_rows()) return;  // another thread was first
  const detail::PlyRows& rows = *rows_;
  Column column = reserved_column(values_.type(), rows.count);
  column.visit([&](auto& values) {
    using T = typename std::remove_reference_t<decltype(values)>::value_type;
    using Values = StridedValues<T, false>;
    const std::byte* first = rows.data() + row_offset_;
    values.insert(values.end(), Values{first, rows.row_size},
                  Values{first + rows.count * rows.row_size, rows.row_size});
  });
  values_ = std::move(column);
  in_rows_.store(false, std::memory_order_release);
}

const Column& PlyProperty::values() const {
  if (in_rows()) gather();
  return values_;
}

Column& PlyProperty::values() {
  if (in_rows()) gather();
  return values_;
}

template <class T>
StridedSpan<T> PlyProperty::in_place() {
  if (is_list_ || type() != scalar_type_of<T>()) {
    throw std::invalid_argument("PLY property '" + name_ + "': in_place of another type than " +
                                std::string(scalar_type_name(type())) + (is_list_ ? " (a list)" : ""));
  }
  if (!in_rows()) return {values_.values<T>().data(), 1};
  std::byte* first = rows_->data() + row_offset_;
  const bool aligned = reinterpret_cast<std::uintptr_t>(first) % alignof(T) == 0 && rows_->row_size % sizeof(T) == 0;
  if (!aligned || rows_->count == 0) return {nullptr, 1};
  return {reinterpret_cast<T*>(first), rows_->row_size / sizeof(T)};
}

template StridedSpan<std::int8_t> PlyProperty::in_place<std::int8_t>();
template StridedSpan<std::uint8_t> PlyProperty::in_place<std::uint8_t>();
template StridedSpan<std::int16_t> PlyProperty::in_place<std::int16_t>();
template StridedSpan<std::uint16_t> PlyProperty::in_place<std::uint16_t>();
template StridedSpan<std::int32_t> PlyProperty::in_place<std::int32_t>();
template StridedSpan<std::uint32_t> PlyProperty::in_place<std::uint32_t>();
template StridedSpan<float> PlyProperty::in_place<float>();
template StridedSpan<double> PlyProperty::in_place<double>();

std::size_t PlyProperty::list_size(std::size_t row) const { return offsets_.at(row + 1) - offsets_.at(row); }

PlyElement::PlyElement(std::string name, std::size_t count) : name_(std::move(name)), count_(count) {
  if (!is_valid_name(name_)) throw std::invalid_argument("PLY element name '" + name_ + "'");
}

PlyElement::PlyElement(const PlyElement& other)
    : name_(other.name_), count_(other.count_), properties_(other.properties_), positions_(other.positions_) {
  if (other.rows_ == nullptr) return;
  rows_ = std::make_shared<detail::PlyRows>(*other.rows_);
  for (auto& property : properties_) {
    if (property.rows() == other.rows_) property.rebind_rows(rows_);
  }
}

PlyElement& PlyElement::operator=(const PlyElement& other) {
  if (this != &other) *this = PlyElement(other);
  return *this;
}

void PlyElement::add_rows(std::shared_ptr<detail::PlyRows> rows,
                          std::span<const std::pair<std::string, ScalarType>> properties) {
  if (rows == nullptr || rows->count != count_ || rows_ != nullptr) {
    throw std::invalid_argument("PLY element '" + name_ + "': rows of another element");
  }
  std::size_t offset = 0;
  for (const auto& [name, type] : properties) {
    check_new_name(name);
    properties_.emplace_back(name, type, rows, offset);
    positions_.emplace(name, properties_.size() - 1);
    offset += scalar_size(type);
  }
  rows_ = std::move(rows);
}

const PlyProperty* PlyElement::find(std::string_view property) const {
  const auto it = positions_.find(property);
  return it == positions_.end() ? nullptr : &properties_[it->second];
}

PlyProperty* PlyElement::find(std::string_view property) {
  const auto it = positions_.find(property);
  return it == positions_.end() ? nullptr : &properties_[it->second];
}

void PlyElement::check_new_name(const std::string& name) const {
  if (find(name) != nullptr) {
    throw std::invalid_argument("PLY element '" + name_ + "' already has a property '" + name + "'");
  }
}

PlyProperty& PlyElement::add_property(std::string name, Column values) {
  check_new_name(name);
  if (values.size() != count_) {
    throw std::invalid_argument("PLY property '" + name + "': " + std::to_string(values.size()) +
                                " values for element '" + name_ + "' of " + std::to_string(count_) + " rows");
  }
  positions_.emplace(name, properties_.size());
  return properties_.emplace_back(std::move(name), std::move(values));
}

PlyProperty& PlyElement::add_list_property(std::string name, ScalarType count_type, std::vector<std::uint64_t> offsets,
                                           Column values) {
  check_new_name(name);
  if (offsets.size() != count_ + 1) {
    throw std::invalid_argument("PLY list property '" + name + "': " + std::to_string(offsets.size()) +
                                " offsets for element '" + name_ + "' of " + std::to_string(count_) + " rows");
  }
  PlyProperty& property = properties_.emplace_back(std::move(name), count_type, std::move(offsets), std::move(values));
  positions_.emplace(property.name(), properties_.size() - 1);
  return property;
}

PlyProperty& PlyElement::add_list_property(std::string name, ScalarType count_type, std::size_t row_size,
                                           Column values) {
  if (values.size() != count_ * row_size) {
    throw std::invalid_argument("PLY list property '" + name + "': " + std::to_string(values.size()) + " values for " +
                                std::to_string(count_) + " rows of " + std::to_string(row_size));
  }
  std::vector<std::uint64_t> offsets(count_ + 1);
  for (std::size_t row = 0; row <= count_; ++row) offsets[row] = row * row_size;
  return add_list_property(std::move(name), count_type, std::move(offsets), std::move(values));
}

bool PlyElement::remove_property(std::string_view property) { return remove_named(properties_, positions_, property); }

// ---------------------------------------------------------------------------------------
// PlyFile

PlyFile::PlyFile(PlyEncoding encoding) : encoding_(encoding) {}

PlyFile PlyFile::load(const std::filesystem::path& path) {
  if (auto file = read_rows(path)) return std::move(*file);
  const detail::MappedFile file(path);
  return parse(file.bytes(), path.string());
}

std::optional<PlyFile> PlyFile::read_rows(const std::filesystem::path& path) {
  // Anything else, and any problem with the file, is parse()'s, which says what it is.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  const struct Closed {
    int fd;
    ~Closed() { ::close(fd); }
  } closed{fd};
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) return std::nullopt;
  const auto size = static_cast<std::size_t>(info.st_size);
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
  const std::string source = path.string();
  const auto read_at = [&](void* into, std::size_t count, std::size_t offset) {
    auto* at = static_cast<char*>(into);
    while (count > 0) {
      const ::ssize_t got = ::pread(fd, at, count, static_cast<::off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw IoError(source + ": cannot read: " + std::strerror(errno));
      if (got == 0) throw IoError(source + ": cannot read: the file was cut short while it was read");
      at += got;
      offset += static_cast<std::size_t>(got);
      count -= static_cast<std::size_t>(got);
    }
  };
  // Large rows in pieces, as kParallelRead says; the error of the first piece that fails.
  const auto read_rows_at = [&](std::byte* into, std::size_t count, std::size_t offset) {
    if (count < kParallelRead) return read_at(into, count, offset);
    const auto address = reinterpret_cast<std::uintptr_t>(into);
    const std::size_t first = kReadPiece - address % kReadPiece;  // to the first boundary
    parallel_indices(1 + (count - first + kReadPiece - 1) / kReadPiece, [&](std::size_t i) {
      const std::size_t begin = i == 0 ? 0 : first + (i - 1) * kReadPiece;
      read_at(into + begin, std::min(i == 0 ? first : kReadPiece, count - begin), offset + begin);
    });
  };
  std::string head(std::min(size, kHeaderLimit), '\0');
  read_at(head.data(), head.size(), 0);
  Header header;
  try {
    header = parse_header(head, source);
  } catch (const InputError&) {
    return std::nullopt;  // a header past the first kHeaderLimit bytes, or a bad one
  }
  if (header.encoding == PlyEncoding::Ascii) return std::nullopt;
  std::uint64_t needed = header.size;
  for (const auto& element : header.elements) {
    std::uint64_t row = 0;
    for (const auto& property : element.properties) {
      if (property.is_list) return std::nullopt;
      row += scalar_size(property.type);
    }
    if (row != 0 && element.count > (std::numeric_limits<std::uint64_t>::max() - needed) / row) return std::nullopt;
    needed += element.count * row;
  }
  if (needed != size) return std::nullopt;  // truncated or too long: parse() says by how much
  check_vertex_element(header, source);

  PlyFile file(header.encoding);
  file.source_name_ = source;
  file.comments_ = header.comments;
  std::size_t offset = header.size;
  for (const auto& element : header.elements) {
    PlyElement& added = file.add_element(element.name, element.count);
    if (element.properties.empty()) continue;
    add_fixed_rows(element, added, offset, needs_swap(header.encoding), [&](std::byte* rows, std::size_t bytes) {
      read_rows_at(rows, bytes, offset);
      offset += bytes;
    });
  }
  file.original_header_ = head.substr(0, header.size);
  file.original_canonical_header_ = file.canonical_header();
  return file;
}

void PlyFile::check_header(const std::filesystem::path& path) {
  const detail::MappedFile file(path);  // mapped: only the header's pages are read
  const std::string source = path.string();
  const std::string_view text(reinterpret_cast<const char*>(file.bytes().data()), file.bytes().size());
  const Header header = parse_header(text, source);
  check_vertex_element(header, source);
  if (header.encoding == PlyEncoding::Ascii) return;
  // Rows of fixed size (no lists): the header alone says how many bytes of data follow.
  std::uint64_t needed = 0;
  for (const auto& element : header.elements) {
    std::uint64_t row = 0;
    for (const auto& property : element.properties) {
      if (property.is_list) return;
      row += scalar_size(property.type);
    }
    if (row != 0 && element.count > (std::numeric_limits<std::uint64_t>::max() - needed) / row) {
      fail(source, "truncated: element '" + element.name + "' needs more bytes than any file holds");
    }
    needed += element.count * row;
  }
  const std::uint64_t present = text.size() - header.size;
  if (present < needed) {
    fail(source, "truncated: the header's elements need " + std::to_string(needed) + " bytes of data, the file has " +
                     std::to_string(present));
  }
}

PlyFile PlyFile::parse(std::span<const std::byte> bytes, std::string_view source_name) {
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const Header header = parse_header(text, source_name);
  check_vertex_element(header, source_name);

  PlyFile file(header.encoding);
  file.source_name_ = std::string(source_name);
  file.comments_ = header.comments;
  if (header.encoding == PlyEncoding::Ascii) {
    TextReader reader(text.substr(header.size), header.lines + 1, source_name);
    for (const auto& element : header.elements) reader.read_element(element, file);
    reader.expect_end();
  } else {
    BinaryReader reader(bytes.subspan(header.size), header.size, needs_swap(header.encoding), source_name);
    for (const auto& element : header.elements) reader.read_element(element, file);
    if (reader.left() != 0) {
      fail(source_name, std::to_string(reader.left()) +
                            " bytes after the last element: the header's element counts do not "
                            "match the data");
    }
  }
  check_face_indices(file);
  file.original_header_ = std::string(text.substr(0, header.size));
  file.original_canonical_header_ = file.canonical_header();
  if (header.encoding == PlyEncoding::Ascii) file.original_ascii_data_ = std::string(text.substr(header.size));
  return file;
}

std::string PlyFile::canonical_header() const {
  std::string out = "ply\nformat ";
  out += ply_encoding_name(encoding_);
  out += " 1.0\n";
  for (const auto& comment : comments_) {
    out += comment.kind == PlyComment::Kind::Comment ? "comment" : "obj_info";
    if (!comment.text.empty()) out += " " + comment.text;
    out += "\n";
  }
  for (const auto& element : elements_) {
    out += "element " + element.name() + " " + std::to_string(element.count()) + "\n";
    for (const auto& property : element.properties()) {
      out += "property ";
      if (property.is_list()) {
        out += "list ";
        out += scalar_type_name(property.count_type());
        out += " ";
      }
      out += scalar_type_name(property.type());
      out += " " + property.name() + "\n";
    }
  }
  out += "end_header\n";
  return out;
}

std::vector<std::byte> PlyFile::serialize() const {
  check_consistent(*this);
  const std::string canonical = canonical_header();
  const std::string& header = written_header(canonical, original_header_, original_canonical_header_);
  std::vector<std::byte> out(header.size());
  std::memcpy(out.data(), header.data(), header.size());
  if (encoding_ == PlyEncoding::Ascii) {
    std::string text;
    // Read as ASCII into the elements there are now: the text as read, numbers updated.
    const bool kept = !original_ascii_data_.empty() &&
                      element_lines(canonical) == element_lines(original_canonical_header_) &&
                      write_ascii_over(elements_, original_ascii_data_, text);
    if (!kept) {
      for (const auto& element : elements_) write_ascii(element, text);
    }
    const std::size_t start = out.size();
    out.resize(start + text.size());
    std::memcpy(out.data() + start, text.data(), text.size());
  } else {
    const bool swap = needs_swap(encoding_);
    for (const auto& element : elements_) write_binary(element, swap, out);
  }
  return out;
}

void PlyFile::write(std::ostream& out) const {
  const auto bytes = serialize();
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void PlyFile::add_comment(std::string text) {
  if (text.find_first_of("\r\n") != std::string::npos) {
    throw std::invalid_argument("PLY comment with a line break");
  }
  comments_.push_back({PlyComment::Kind::Comment, std::move(text)});
}

void PlyFile::add_obj_info(std::string text) {
  if (text.find_first_of("\r\n") != std::string::npos) {
    throw std::invalid_argument("PLY obj_info with a line break");
  }
  comments_.push_back({PlyComment::Kind::ObjInfo, std::move(text)});
}

const PlyElement* PlyFile::find_element(std::string_view name) const {
  const auto it = positions_.find(name);
  return it == positions_.end() ? nullptr : &elements_[it->second];
}

PlyElement* PlyFile::find_element(std::string_view name) {
  const auto it = positions_.find(name);
  return it == positions_.end() ? nullptr : &elements_[it->second];
}

PlyElement& PlyFile::add_element(std::string name, std::size_t count) {
  if (find_element(name) != nullptr) {
    throw std::invalid_argument("PLY file already has an element '" + name + "'");
  }
  PlyElement& element = elements_.emplace_back(std::move(name), count);
  positions_.emplace(element.name(), elements_.size() - 1);
  return element;
}

bool PlyFile::remove_element(std::string_view name) { return remove_named(elements_, positions_, name); }

std::size_t PlyFile::point_count() const {
  const auto* vertex = find_element("vertex");
  return vertex == nullptr ? 0 : vertex->count();
}

std::vector<AttributeInfo> PlyFile::attributes() const {
  std::vector<AttributeInfo> out;
  if (const auto* vertex = find_element("vertex")) {
    for (const auto& property : vertex->properties()) {
      out.push_back({property.name(), property.type(), property.is_list()});
    }
  }
  return out;
}

std::vector<double> PlyFile::read_scalar(std::string_view name) const {
  std::vector<double> out(point_count());
  read_scalar_range(name, 0, out);
  return out;
}

void PlyFile::read_scalar_range(std::string_view name, std::size_t begin, std::span<double> out) const {
  const PlyProperty& property = vertex_scalar(*this, name);
  if (!property.in_rows()) return property.values().to_doubles(begin, out);
  for_rows_range(property, begin, out.size(), [&](auto tag, const std::byte* at, std::size_t stride) {
    using T = decltype(tag);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<double>(load_scalar<T>(at + i * stride, false));
  });
}

void PlyFile::write_scalar_range(std::string_view name, std::size_t begin, std::span<const double> values) {
  PlyProperty& property = vertex_scalar(*this, name);
  if (!property.in_rows()) return property.values().assign_doubles(begin, values);
  for_rows_range(property, begin, values.size(), [&](auto tag, std::byte* at, std::size_t stride) {
    using T = decltype(tag);
    for (std::size_t i = 0; i < values.size(); ++i)
      store_scalar(at + i * stride, convert_from_double<T>(values[i]), false);
  });
}

std::vector<double> PlyFile::read_vec3(const std::array<std::string, 3>& names) const {
  std::vector<double> out(3 * point_count());
  read_vec3_range(names, 0, out);
  return out;
}

void PlyFile::write_vec3(const std::array<std::string, 3>& names, std::span<const double> xyz) {
  if (xyz.size() != 3 * point_count()) return PointFile::write_vec3(names, xyz);  // its message
  write_vec3_range(names, 0, xyz);
}

void PlyFile::read_vec3_range(const std::array<std::string, 3>& names, std::size_t begin, std::span<double> xyz) const {
  const auto axes = vec3_in_rows(*this, names);
  if (!axes) return PointFile::read_vec3_range(names, begin, xyz);
  for_vec3_rows(
      *axes, begin, xyz.size() / 3,
      [&](std::size_t axis, auto tag, const std::byte* at, std::size_t stride, std::size_t first, std::size_t last) {
        using T = decltype(tag);
        for (std::size_t i = first; i < last; ++i, at += stride)
          xyz[3 * i + axis] = static_cast<double>(load_scalar<T>(at, false));
      });
}

void PlyFile::write_vec3_range(const std::array<std::string, 3>& names, std::size_t begin,
                               std::span<const double> xyz) {
  const auto axes = vec3_in_rows(*this, names);
  if (!axes) return PointFile::write_vec3_range(names, begin, xyz);
  for_vec3_rows(
      *axes, begin, xyz.size() / 3,
      [&](std::size_t axis, auto tag, std::byte* at, std::size_t stride, std::size_t first, std::size_t last) {
        using T = decltype(tag);
        for (std::size_t i = first; i < last; ++i, at += stride)
          store_scalar(at, convert_from_double<T>(xyz[3 * i + axis]), false);
      });
}

void PlyFile::write_scalar(std::string_view name, std::span<const double> values) {
  (void)vertex_scalar(*this, name);
  if (values.size() != point_count()) {
    throw std::invalid_argument(source_name_ + ": write_scalar '" + std::string(name) +
                                "': " + std::to_string(values.size()) + " values for " + std::to_string(point_count()) +
                                " points");
  }
  write_scalar_range(name, 0, values);
}

std::vector<std::string> PlyFile::add_float_attribute(const std::string& name, std::size_t components) {
  std::vector<std::string> names;
  if (components == 3) {
    const bool short_spelling = name == "v" || name == "n";
    for (const char* axis : {"x", "y", "z"}) names.push_back(name + (short_spelling ? "" : "_") + axis);
  } else {
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t c = 0; c < 3; ++c) names.push_back(name + "_" + std::to_string(r) + std::to_string(c));
    }
  }
  PlyElement* vertex = find_element("vertex");
  for (const std::string& n : names) {
    if (vertex->find(n) != nullptr) throw InputError("attribute '" + n + "' exists already");
  }
  for (const std::string& n : names) vertex->add_property(n, Column(std::vector<float>(vertex->count(), 0.0f)));
  return names;
}

void PlyFile::save(const std::filesystem::path& path) const {
  if (encoding_ == PlyEncoding::Ascii) {
    const auto bytes = serialize();
    write_file_atomically(path, [&](std::ostream& out) {
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    });
    return;
  }
  // Binary: serialize()'s bytes, streamed. Rows of fixed size go out a block at a time
  // through one buffer, so that a large file is never held twice (a 744 MB copy of fresh
  // memory took as long to fault in as to write); rows as read, changed in place, in one
  // piece from where they are.
  check_consistent(*this);
  const std::string canonical = canonical_header();
  const std::string& header = written_header(canonical, original_header_, original_canonical_header_);
  const bool swap = needs_swap(encoding_);
  AtomicFile file(path);
  std::ostream& out = file.stream();
  const auto put = [&](std::span<const std::byte> bytes) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  };
  put(std::as_bytes(std::span(header)));
  std::vector<std::byte> block;
  for (const auto& element : elements_) {
    if (element.properties().empty()) continue;
    block.clear();
    if (has_lists(element)) {
      write_binary(element, swap, block);
      put(block);
      continue;
    }
    if (!swap && rows_are_layout(element) && all_in_rows(element)) {
      write_bulk(file, element.rows()->all(), path.string());
      continue;
    }
    const std::size_t row_size = fixed_row_size(element);
    const std::size_t block_rows = std::max<std::size_t>(1, kBlockBytes / row_size);
    for (std::size_t first = 0; first < element.count(); first += block_rows) {
      const std::size_t last = std::min(element.count(), first + block_rows);
      block.resize((last - first) * row_size);
      scatter_rows(element, swap, row_size, first, last, block.data());
      put(block);
    }
  }
  file.commit();
}

Polygons PlyFile::polygons() const {
  Polygons out;
  const auto* list = face_index_list(*this);
  if (list == nullptr) return out;
  const auto offsets = list->offsets();
  out.offsets.assign(offsets.begin(), offsets.end());
  out.indices.reserve(list->values().size());
  list->values().visit([&](const auto& values) {
    for (const auto index : values) out.indices.push_back(static_cast<std::uint32_t>(index));
  });
  return out;
}

std::vector<std::string> PlyFile::face_attributes() const {
  std::vector<std::string> out;
  if (const auto* face = find_element("face")) {
    for (const auto& property : face->properties()) {
      if (!property.is_list()) out.push_back(property.name());
    }
  }
  return out;
}

std::vector<double> PlyFile::read_face_scalar(std::string_view name) const {
  const auto* face = find_element("face");
  const auto* property = face == nullptr ? nullptr : face->find(name);
  if (property == nullptr) fail(source_name_, "no face attribute " + quote(name));
  if (property->is_list()) fail(source_name_, "face attribute " + quote(name) + " is a list, not a scalar");
  return property->values().to_doubles();
}

std::string PlyFile::describe() const { return "ply " + std::string(ply_encoding_name(encoding_)); }

std::vector<std::string> PlyFile::extra_content() const {
  std::vector<std::string> out;
  for (const auto& comment : comments_) {
    out.push_back((comment.kind == PlyComment::Kind::Comment ? "comment " : "obj_info ") + comment.text);
  }
  for (const auto& element : elements_) {
    if (element.name() == "vertex") continue;
    std::string line = "element " + element.name() + " " + std::to_string(element.count());
    std::string separator = ": ";
    for (const auto& property : element.properties()) {
      line += separator;
      separator = ", ";
      if (property.is_list()) {
        line += "list " + std::string(scalar_type_name(property.count_type())) + " ";
      }
      line += std::string(scalar_type_name(property.type())) + " " + property.name();
    }
    out.push_back(std::move(line));
  }
  return out;
}

std::unique_ptr<PointFile> PlyFile::clone() const { return std::make_unique<PlyFile>(*this); }

}  // namespace probedeform::io
