#include "rig/rig_json.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <memory>
#include <system_error>
#include <unordered_set>
#include <utility>

#include "util/error.hpp"

namespace probedeform::detail {

void JsonTree::clear() {
  nodes_.clear();
  children_.clear();
  chars_.clear();
}

// ---------------------------------------------------------------------------------------
// Building a tree from the reader's events. (nlohmann's tree with its parse callback cost
// n² in the probes of a rig: after every object it scans the whole parent container; and
// building, then freeing, a tree of a million probes cost more than reading them.)

namespace {

// The deepest nesting read. A rig needs a handful of levels; the limit keeps a file of
// a billion '[' from taking the machine's memory for the stack of open containers.
constexpr std::size_t kMaxDepth = 1000;

}  // namespace

class JsonTreeBuilder {
 public:
  JsonTreeBuilder(std::string_view source, std::string_view streamed_key, JsonElementSink& sink, JsonTree& tree)
      : source_(source), streamed_key_(streamed_key), sink_(sink), tree_(tree) {}

  std::size_t streamed_count() const { return streamed_count_; }
  std::size_t depth() const { return open_.size(); }
  bool in_array() const { return open_.back().is_array; }

  void null() { scalar(JsonTree::Node{}); }
  void boolean(bool value) {
    JsonTree::Node node;
    node.kind = JsonValue::Kind::Boolean;
    node.boolean = value;
    scalar(node);
  }
  void number(double value) {
    JsonTree::Node node;
    node.kind = JsonValue::Kind::Number;
    node.number = value;
    scalar(node);
  }
  void string(std::string_view value) {
    JsonTree::Node node;
    node.kind = JsonValue::Kind::String;
    scalar(node, value);
  }

  void start_object() { open(JsonValue::Kind::Object); }
  void start_array() { open(JsonValue::Kind::Array); }
  void end() { close(); }

  void key(std::string_view key) {
    Level& level = open_.back();
    level.key.assign(key);
    level.drop_next = key.starts_with('_');
    if (level.tree == nullptr || level.drop_next) return;
    if (has_key(level)) throw InputError(std::string(source_) + ": " + path() + ": duplicate key");
    level.key_first = level.tree->chars_.size();
    level.tree->chars_ += key;
    if (level.keys) level.keys->insert(level.key);
  }

  // The key path of the value being read, e.g. "probes[0].pose.translate[1]".
  std::string path() const {
    std::string result;
    for (const Level& level : open_) {
      if (level.is_array) {
        result += "[" + std::to_string(level.index) + "]";
      } else {
        if (!result.empty()) result += ".";
        result += level.key;
      }
    }
    return result;
  }

 private:
  // An open container.
  struct Level {
    bool is_array = false;
    bool streams = false;           // the streamed top-level array
    JsonTree* tree = nullptr;       // the tree it is in; null inside a dropped value
    std::size_t node = 0;           // its node there
    std::size_t first_pending = 0;  // its children: pending_[first_pending ..]
    std::size_t index = 0;          // arrays: the element being read
    std::string key;                // objects: the member being read
    std::size_t key_first = 0;      // ... and where its key lies in tree->chars_
    bool drop_next = false;         // objects: that member's key begins with '_'
    // Objects with many keys: those keys, for the duplicate check.
    std::unique_ptr<std::unordered_set<std::string>> keys;
  };

  // The tree a new value goes into, or null if it is dropped. An element of the streamed
  // array starts the element tree afresh.
  JsonTree* target() {
    if (open_.empty()) return &tree_;
    Level& level = open_.back();
    if (level.streams) {
      if (!sending_) return nullptr;
      element_.clear();
      return &element_;
    }
    return level.drop_next ? nullptr : level.tree;
  }

  // Adds `node` to `tree` as the next child of the open container (or as the root) and
  // returns its index.
  std::size_t place(JsonTree& tree, const JsonTree::Node& node) {
    const std::size_t index = tree.nodes_.size();
    tree.nodes_.push_back(node);
    if (!open_.empty() && !open_.back().streams) {
      const Level& level = open_.back();
      const bool is_member = !level.is_array;
      pending_.push_back({index, is_member ? level.key_first : 0, is_member ? level.key.size() : 0});
    }
    return index;
  }

  // A value without children; a string's characters are `chars`.
  void scalar(JsonTree::Node node, std::string_view chars = {}) {
    JsonTree* tree = target();
    if (tree != nullptr) {
      if (node.kind == JsonValue::Kind::String) {
        node.first = tree->chars_.size();
        node.size = chars.size();
        tree->chars_ += chars;
      }
      place(*tree, node);
    }
    element_done(tree == &element_ && open_.back().streams);
  }

  void open(JsonValue::Kind kind) {
    JsonTree* tree = target();
    Level level;
    level.is_array = kind == JsonValue::Kind::Array;
    level.streams = level.is_array && open_.size() == 1 && !open_[0].is_array && open_[0].tree != nullptr &&
                    !open_[0].drop_next && open_[0].key == streamed_key_;
    level.tree = tree;
    if (tree != nullptr) {
      JsonTree::Node node;
      node.kind = kind;
      level.node = place(*tree, node);
    }
    level.first_pending = pending_.size();  // after its own entry in its parent's children
    open_.push_back(std::move(level));
  }

  void close() {
    Level& level = open_.back();
    if (level.tree != nullptr) {
      // The children, in order, move from the pending stack to the tree.
      JsonTree& tree = *level.tree;
      JsonTree::Node& node = tree.nodes_[level.node];
      node.first = tree.children_.size();
      node.size = pending_.size() - level.first_pending;
      tree.children_.insert(tree.children_.end(), pending_.begin() + static_cast<std::ptrdiff_t>(level.first_pending),
                            pending_.end());
      pending_.resize(level.first_pending);
    }
    const bool was_element = level.tree == &element_ && level.node == 0;
    if (level.streams) streamed_count_ = level.index;
    open_.pop_back();
    element_done(was_element);
  }

  // After a value (a scalar, or a container closed) in the open container.
  void element_done(bool complete_element) {
    if (open_.empty()) return;
    Level& level = open_.back();
    if (level.streams && complete_element) sending_ = sink_.take(element_.root(), level.index);
    if (level.is_array) ++level.index;
    level.drop_next = false;
  }

  // Whether the open object already has the key just read. Objects have a handful of
  // keys; one with many is indexed once a scan would cost more.
  bool has_key(Level& level) {
    constexpr std::size_t kScanned = 32;
    const auto first = pending_.begin() + static_cast<std::ptrdiff_t>(level.first_pending);
    const std::string_view chars = level.tree->chars_;
    const auto key_of = [&](const JsonTree::Child& child) { return chars.substr(child.key_first, child.key_size); };
    if (!level.keys && pending_.end() - first < static_cast<std::ptrdiff_t>(kScanned)) {
      return std::any_of(first, pending_.end(),
                         [&](const JsonTree::Child& child) { return key_of(child) == level.key; });
    }
    if (!level.keys) {
      level.keys = std::make_unique<std::unordered_set<std::string>>();
      for (auto it = first; it != pending_.end(); ++it) level.keys->emplace(key_of(*it));
    }
    return level.keys->contains(level.key);
  }

  std::string_view source_;
  std::string_view streamed_key_;
  JsonElementSink& sink_;
  JsonTree& tree_;
  JsonTree element_;  // the streamed element being read
  bool sending_ = true;
  std::size_t streamed_count_ = 0;
  std::vector<Level> open_;
  std::vector<JsonTree::Child> pending_;  // the children of the open containers, in order
};

namespace {

// ---------------------------------------------------------------------------------------
// The reader: RFC 8259 JSON, strictly (no comments, no trailing commas, strings of valid
// UTF-8 without raw control characters), one pass over the text.

class Reader {
 public:
  Reader(std::string_view text, std::string_view source, JsonTreeBuilder& builder)
      : text_(text), source_(source), builder_(builder) {}

  void read() {
    // A UTF-8 byte order mark is not JSON, but editors write one.
    if (text_.starts_with("\xEF\xBB\xBF")) at_ = 3;
    value();
    while (builder_.depth() > 0) {
      const char close = builder_.in_array() ? ']' : '}';
      skip_space();
      if (at_ < text_.size() && text_[at_] == ',') {
        ++at_;
        if (!builder_.in_array()) member_key();
        value();
      } else if (at_ < text_.size() && text_[at_] == close) {
        ++at_;
        builder_.end();
      } else {
        fail_before(std::string("expected ',' or '") + close + "'");
      }
    }
    skip_space();
    if (at_ != text_.size()) fail_before("expected the end of the text after the JSON value");
  }

 private:
  [[noreturn]] void fail_at(std::size_t offset, const std::string& what) const {
    // Bytes count from 1, and the end of the text is the byte after its last.
    throw InputError(std::string(source_) + ": invalid JSON at byte " + std::to_string(offset + 1) + ": " + what);
  }
  // At the character about to be read (or the end of the text).
  [[noreturn]] void fail_before(const std::string& what) const {
    if (at_ >= text_.size()) fail_at(text_.size(), what + ", got the end of the text");
    fail_at(at_, what + ", got " + shown(text_[at_]));
  }

  static std::string shown(char c) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7f) return std::string("'") + c + "'";
    constexpr std::string_view hex = "0123456789abcdef";
    return std::string("byte 0x") + hex[byte >> 4] + hex[byte & 15];
  }

  void skip_space() {
    while (at_ < text_.size()) {
      const char c = text_[at_];
      if (c != ' ' && c != '\n' && c != '\r' && c != '\t') return;
      ++at_;
    }
  }

  // Skips white space, then `c`, or fails with `what`.
  void expect(char c, const std::string& what) {
    skip_space();
    if (at_ >= text_.size() || text_[at_] != c) fail_before(what);
    ++at_;
  }

  // One value; an object or array is opened (its members follow in read()'s loop).
  void value() {
    skip_space();
    if (at_ >= text_.size()) fail_before("expected a value");
    const char c = text_[at_];
    switch (c) {
      case '{':
        ++at_;
        open();
        builder_.start_object();
        skip_space();
        if (at_ < text_.size() && text_[at_] == '}') {
          ++at_;
          builder_.end();
          return;
        }
        member_key();
        return value();
      case '[':
        ++at_;
        open();
        builder_.start_array();
        skip_space();
        if (at_ < text_.size() && text_[at_] == ']') {
          ++at_;
          builder_.end();
          return;
        }
        return value();
      case '"':
        builder_.string(string());
        return;
      case 't':
        literal("true");
        builder_.boolean(true);
        return;
      case 'f':
        literal("false");
        builder_.boolean(false);
        return;
      case 'n':
        literal("null");
        builder_.null();
        return;
      default:
        if (c == '-' || (c >= '0' && c <= '9')) {
          builder_.number(number());
          return;
        }
        fail_before("expected a value");
    }
  }

  void open() {
    if (builder_.depth() >= kMaxDepth) {
      fail_at(at_ - 1, "nested deeper than " + std::to_string(kMaxDepth) + " arrays and objects");
    }
  }

  // A member's key and its ':'.
  void member_key() {
    skip_space();
    if (at_ >= text_.size() || text_[at_] != '"') fail_before("expected a string key");
    builder_.key(string());
    expect(':', "expected ':' after the key");
  }

  void literal(std::string_view word) {
    if (text_.substr(at_, word.size()) != word) fail_before("expected a value");
    at_ += word.size();
  }

  double number() {
    const std::size_t start = at_;
    const auto digits = [&] {
      const std::size_t first = at_;
      while (at_ < text_.size() && text_[at_] >= '0' && text_[at_] <= '9') ++at_;
      return at_ - first;
    };
    if (text_[at_] == '-') ++at_;
    const std::size_t integer_start = at_;
    const std::size_t integer_digits = digits();
    if (integer_digits == 0) fail_before("expected a digit");
    if (integer_digits > 1 && text_[integer_start] == '0') {
      fail_at(integer_start, "a number cannot start with 0 followed by digits");
    }
    if (at_ < text_.size() && text_[at_] == '.') {
      ++at_;
      if (digits() == 0) fail_before("expected a digit after the decimal point");
    }
    if (at_ < text_.size() && (text_[at_] == 'e' || text_[at_] == 'E')) {
      ++at_;
      if (at_ < text_.size() && (text_[at_] == '+' || text_[at_] == '-')) ++at_;
      if (digits() == 0) fail_before("expected a digit in the exponent");
    }
    const std::string_view literal = text_.substr(start, at_ - start);
    double value = 0.0;
    const auto result = std::from_chars(literal.data(), literal.data() + literal.size(), value);
    if (result.ec == std::errc::result_out_of_range) {
      // Beyond the double range either way: too small rounds to zero, too large is an error
      // the parser would otherwise meet as an infinity.
      if (!below_one(literal)) {
        const std::string at = builder_.path();
        throw InputError(std::string(source_) + ": " + (at.empty() ? "" : at + ": ") +
                         "expected a finite number (got " + std::string(literal) + ")");
      }
      value = literal.starts_with('-') ? -0.0 : 0.0;
    } else if (result.ec != std::errc() || result.ptr != literal.data() + literal.size()) {
      fail_at(start, "not a number");  // the grammar above admits only what from_chars reads
    }
    return value;
  }

  // Whether a number literal's magnitude is below 1: its first nonzero digit's power of
  // ten, with the exponent, is negative.
  static bool below_one(std::string_view literal) {
    const std::size_t e = literal.find_first_of("eE");
    const std::string_view mantissa = literal.substr(0, e);
    long long exponent = 0;
    if (e != std::string_view::npos) {
      std::string_view digits = literal.substr(e + 1);
      const bool negative = digits.starts_with('-');
      if (digits.starts_with('-') || digits.starts_with('+')) digits.remove_prefix(1);
      for (const char c : digits) {
        exponent = std::min<long long>(exponent * 10 + (c - '0'), 1'000'000'000'000LL);
      }
      if (negative) exponent = -exponent;
    }
    const std::size_t point = std::min(mantissa.find('.'), mantissa.size());
    const std::size_t first = mantissa.find_first_of("123456789");
    if (first == std::string_view::npos) return true;  // zero
    const long long power =
        first < point ? static_cast<long long>(point - first) - 1 : -static_cast<long long>(first - point);
    return power + exponent < 0;
  }

  // A string, its opening quote at at_; its characters, unescaped.
  std::string_view string() {
    ++at_;
    const std::size_t start = at_;
    // The common case: no escapes, ASCII.
    while (at_ < text_.size()) {
      const auto c = static_cast<unsigned char>(text_[at_]);
      if (c == '"') return text_.substr(start, at_++ - start);
      if (c == '\\' || c < 0x20 || c >= 0x80) break;
      ++at_;
    }
    scratch_.assign(text_.substr(start, at_ - start));
    while (true) {
      if (at_ >= text_.size()) fail_at(text_.size(), "the text ends inside a string");
      const auto c = static_cast<unsigned char>(text_[at_]);
      if (c == '"') {
        ++at_;
        return scratch_;
      }
      if (c < 0x20) fail_at(at_, "a control character (" + shown(text_[at_]) + ") in a string; write it as an escape");
      if (c == '\\') {
        escape();
      } else if (c >= 0x80) {
        utf8_sequence();
      } else {
        scratch_.push_back(static_cast<char>(c));
        ++at_;
      }
    }
  }

  // One escape, its backslash at at_, appended to scratch_ as UTF-8.
  void escape() {
    const std::size_t start = at_++;
    if (at_ >= text_.size()) fail_at(text_.size(), "the text ends inside a string");
    const char c = text_[at_++];
    switch (c) {
      case '"':
        scratch_ += '"';
        return;
      case '\\':
        scratch_ += '\\';
        return;
      case '/':
        scratch_ += '/';
        return;
      case 'b':
        scratch_ += '\b';
        return;
      case 'f':
        scratch_ += '\f';
        return;
      case 'n':
        scratch_ += '\n';
        return;
      case 'r':
        scratch_ += '\r';
        return;
      case 't':
        scratch_ += '\t';
        return;
      case 'u':
        break;
      default:
        fail_at(start, "an unknown escape '\\" + std::string(1, c) + "'");
    }
    std::uint32_t code = hex4(start);
    if (code >= 0xDC00 && code <= 0xDFFF) fail_at(start, "a low surrogate \\u escape without a high one before it");
    if (code >= 0xD800 && code <= 0xDBFF) {
      // A high surrogate: the low half must follow as a second escape.
      if (text_.substr(at_, 2) != "\\u") fail_at(start, "a high surrogate \\u escape without a low one after it");
      at_ += 2;
      const std::uint32_t low = hex4(start);
      if (low < 0xDC00 || low > 0xDFFF) fail_at(start, "a high surrogate \\u escape without a low one after it");
      code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
    }
    append_utf8(code);
  }

  std::uint32_t hex4(std::size_t escape_start) {
    if (text_.size() - at_ < 4) fail_at(escape_start, "a \\u escape needs 4 hexadecimal digits");
    std::uint32_t code = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = text_[at_++];
      std::uint32_t digit = 0;
      if (c >= '0' && c <= '9') {
        digit = static_cast<std::uint32_t>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        digit = static_cast<std::uint32_t>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        digit = static_cast<std::uint32_t>(c - 'A' + 10);
      } else {
        fail_at(escape_start, "a \\u escape needs 4 hexadecimal digits");
      }
      code = code * 16 + digit;
    }
    return code;
  }

  void append_utf8(std::uint32_t code) {
    if (code < 0x80) {
      scratch_ += static_cast<char>(code);
    } else if (code < 0x800) {
      scratch_ += static_cast<char>(0xC0 | (code >> 6));
      scratch_ += static_cast<char>(0x80 | (code & 0x3F));
    } else if (code < 0x10000) {
      scratch_ += static_cast<char>(0xE0 | (code >> 12));
      scratch_ += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      scratch_ += static_cast<char>(0x80 | (code & 0x3F));
    } else {
      scratch_ += static_cast<char>(0xF0 | (code >> 18));
      scratch_ += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
      scratch_ += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      scratch_ += static_cast<char>(0x80 | (code & 0x3F));
    }
  }

  // One multi-byte UTF-8 character at at_, checked (RFC 3629: shortest form, no
  // surrogates, at most U+10FFFF) and appended to scratch_.
  void utf8_sequence() {
    const std::size_t start = at_;
    const auto lead = static_cast<unsigned char>(text_[at_]);
    std::size_t length = 0;
    std::uint32_t code = 0;
    if (lead >= 0xC2 && lead <= 0xDF) {
      length = 2;
      code = lead & 0x1F;
    } else if (lead >= 0xE0 && lead <= 0xEF) {
      length = 3;
      code = lead & 0x0F;
    } else if (lead >= 0xF0 && lead <= 0xF4) {
      length = 4;
      code = lead & 0x07;
    } else {
      fail_at(start, "invalid UTF-8 in a string");
    }
    if (text_.size() - start < length) fail_at(start, "invalid UTF-8 in a string");
    for (std::size_t i = 1; i < length; ++i) {
      const auto byte = static_cast<unsigned char>(text_[start + i]);
      if ((byte & 0xC0) != 0x80) fail_at(start, "invalid UTF-8 in a string");
      code = (code << 6) | (byte & 0x3F);
    }
    constexpr std::array<std::uint32_t, 5> smallest = {0, 0, 0x80, 0x800, 0x10000};
    if (code < smallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) {
      fail_at(start, "invalid UTF-8 in a string");
    }
    scratch_.append(text_.substr(start, length));
    at_ += length;
  }

  std::string_view text_;
  std::string_view source_;
  JsonTreeBuilder& builder_;
  std::size_t at_ = 0;
  std::string scratch_;  // a string with escapes or non-ASCII characters, as read
};

}  // namespace

std::size_t read_json(std::string_view text, std::string_view source, std::string_view streamed_key,
                      JsonElementSink& sink, JsonTree& tree) {
  tree.clear();
  JsonTreeBuilder builder(source, streamed_key, sink, tree);
  Reader(text, source, builder).read();
  return builder.streamed_count();
}

}  // namespace probedeform::detail
