// Tests for src/rig/rig_json.cpp: RFC 8259 read strictly into the compact tree, the
// elements of the streamed array sent one by one, and the rig's own rules (doubled keys,
// '_' keys dropped, overflowing numbers named by key path).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "rig/rig_json.hpp"
#include "util/error.hpp"

namespace probedeform::detail {
namespace {

std::string show(JsonValue value);

// Keeps every streamed element as text, to check what arrived and in which order.
class Collect final : public JsonElementSink {
 public:
  explicit Collect(std::size_t stop_after = SIZE_MAX) : stop_after_(stop_after) {}

  bool take(JsonValue element, std::size_t index) override {
    indices.push_back(index);
    texts.push_back(show(element));
    return indices.size() < stop_after_;
  }

  std::vector<std::size_t> indices;
  std::vector<std::string> texts;

 private:
  std::size_t stop_after_;
};

// The value in a canonical text: keys in file order, numbers with %.17g.
std::string show(JsonValue value) {
  switch (value.kind()) {
    case JsonValue::Kind::Null:
      return "null";
    case JsonValue::Kind::Boolean:
      return "bool";  // the tree keeps it; rigs never read one
    case JsonValue::Kind::Number: {
      char text[32];
      std::snprintf(text, sizeof text, "%.17g", value.number());
      return text;
    }
    case JsonValue::Kind::String:
      return "\"" + std::string(value.string()) + "\"";
    case JsonValue::Kind::Array: {
      std::string out = "[";
      for (std::size_t i = 0; i < value.size(); ++i) out += (i ? "," : "") + show(value[i]);
      return out + "]";
    }
    case JsonValue::Kind::Object: {
      std::string out = "{";
      for (std::size_t i = 0; i < value.size(); ++i) {
        out += (i ? "," : "") + std::string(value.key(i)) + ":" + show(value[i]);
      }
      return out + "}";
    }
  }
  return "?";
}

std::string read(const std::string& text) {
  Collect sink;
  JsonTree tree;
  read_json(text, "t.json", "probes", sink, tree);
  return show(tree.root());
}

std::string error_of(const std::string& text) {
  try {
    read(text);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST(RigJson, ReadsEveryKindInFileOrder) {
  EXPECT_EQ(read(R"( {"z": 1, "a": [true, false, null, -0.5e1, "s"], "m": {}, "e": []} )"),
            R"({z:1,a:[bool,bool,null,-5,"s"],m:{},e:[]})");
  EXPECT_EQ(read("3"), "3");
  EXPECT_EQ(read("\xEF\xBB\xBF[1]"), "[1]");  // an editor's byte order mark
}

// Numbers go through from_chars: exact, and beyond the double range only an overflow is
// an error (an underflow is a zero, as strtod would read it).
TEST(RigJson, Numbers) {
  EXPECT_EQ(read("[0.1, 1e300, -0, 12345678901234567890, 2e-324, -1e-400, 4.9e-324]"),
            "[0.10000000000000001,1.0000000000000001e+300,-0,1.2345678901234567e+19,0,-0,4.9406564584124654e-324]");
  EXPECT_EQ(error_of(R"({"a": {"b": [0, 1e400]}})"), "t.json: a.b[1]: expected a finite number (got 1e400)");
  EXPECT_EQ(error_of("[-1e999]"), "t.json: [0]: expected a finite number (got -1e999)");
  EXPECT_EQ(error_of("[0.0000001e309]"), "");  // 1e302: the digits before the exponent count
  EXPECT_EQ(error_of("[01]"), "t.json: invalid JSON at byte 2: a number cannot start with 0 followed by digits");
  EXPECT_EQ(error_of("[1.]"), "t.json: invalid JSON at byte 4: expected a digit after the decimal point, got ']'");
  EXPECT_EQ(error_of("[1e+]"), "t.json: invalid JSON at byte 5: expected a digit in the exponent, got ']'");
  EXPECT_EQ(error_of("[-]"), "t.json: invalid JSON at byte 3: expected a digit, got ']'");
  EXPECT_EQ(error_of("[+1]"), "t.json: invalid JSON at byte 2: expected a value, got '+'");
  EXPECT_EQ(error_of("[.5]"), "t.json: invalid JSON at byte 2: expected a value, got '.'");
}

TEST(RigJson, Strings) {
  EXPECT_EQ(read(R"(["a\"b\\c\/d\b\f\n\r\t", "\u00e9\u20ac\ud83d\ude00", "é€😀"])"),
            "[\"a\"b\\c/d\b\f\n\r\t\",\"é€😀\",\"é€😀\"]");
  EXPECT_EQ(error_of("[\"a\tb\"]"),
            "t.json: invalid JSON at byte 4: a control character (byte 0x09) in a string; write it as an escape");
  EXPECT_EQ(error_of(R"(["\x"])"), "t.json: invalid JSON at byte 3: an unknown escape '\\x'");
  EXPECT_EQ(error_of(R"(["\u12"])"), "t.json: invalid JSON at byte 3: a \\u escape needs 4 hexadecimal digits");
  EXPECT_EQ(error_of(R"(["\ud83d"])"),
            "t.json: invalid JSON at byte 3: a high surrogate \\u escape without a low one after it");
  EXPECT_EQ(error_of(R"(["\ude00"])"),
            "t.json: invalid JSON at byte 3: a low surrogate \\u escape without a high one before it");
  // Overlong, surrogate, beyond U+10FFFF, a lone continuation byte, cut short.
  for (const char* bad : {"\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\x80", "\xE2\x82"}) {
    EXPECT_EQ(error_of(std::string("[\"") + bad + "\"]"), "t.json: invalid JSON at byte 3: invalid UTF-8 in a string")
        << bad;
  }
  EXPECT_EQ(error_of("[\"abc"), "t.json: invalid JSON at byte 6: the text ends inside a string");
}

// Every message names the byte (counted from 1; the end of the text is the byte after
// it) and says what was expected there.
TEST(RigJson, SyntaxErrorsNameTheByte) {
  EXPECT_EQ(error_of(""), "t.json: invalid JSON at byte 1: expected a value, got the end of the text");
  EXPECT_EQ(error_of("{\"a\": 1,}"), "t.json: invalid JSON at byte 9: expected a string key, got '}'");
  EXPECT_EQ(error_of("[1,]"), "t.json: invalid JSON at byte 4: expected a value, got ']'");
  EXPECT_EQ(error_of("[1 2]"), "t.json: invalid JSON at byte 4: expected ',' or ']', got '2'");
  EXPECT_EQ(error_of("{\"a\" 1}"), "t.json: invalid JSON at byte 6: expected ':' after the key, got '1'");
  EXPECT_EQ(error_of("{\"a\": 1"), "t.json: invalid JSON at byte 8: expected ',' or '}', got the end of the text");
  EXPECT_EQ(error_of("[tru]"), "t.json: invalid JSON at byte 2: expected a value, got 't'");
  EXPECT_EQ(error_of("[1] x"),
            "t.json: invalid JSON at byte 5: expected the end of the text after the JSON value, got 'x'");
  EXPECT_EQ(error_of("[1] // note"),
            "t.json: invalid JSON at byte 5: expected the end of the text after the JSON value, got '/'");
  EXPECT_EQ(error_of(std::string("[1\0]", 4)), "t.json: invalid JSON at byte 3: expected ',' or ']', got byte 0x00");
}

// A rig needs a handful of levels; a file of nothing but '[' must fail, not take the
// machine's memory.
TEST(RigJson, DepthIsLimited) {
  EXPECT_EQ(error_of(std::string(1000, '[') + std::string(1000, ']')), "");
  EXPECT_EQ(error_of(std::string(1001, '[')),
            "t.json: invalid JSON at byte 1001: nested deeper than 1000 arrays and objects");
  EXPECT_EQ(error_of(std::string(5'000'000, '[')),
            "t.json: invalid JSON at byte 1001: nested deeper than 1000 arrays and objects");
}

TEST(RigJson, DuplicateKeys) {
  EXPECT_EQ(error_of(R"({"a": {"b": 1, "c": 2, "b": 3}})"), "t.json: a.b: duplicate key");
  // Past the object size where keys are hashed instead of scanned.
  std::string many = "{";
  for (int i = 0; i < 100; ++i) many += "\"k" + std::to_string(i) + "\": " + std::to_string(i) + ", ";
  EXPECT_EQ(error_of(many + "\"k99\": 0}"), "t.json: k99: duplicate key");
  EXPECT_EQ(error_of(many + "\"k0\": 0}"), "t.json: k0: duplicate key");
  EXPECT_EQ(error_of(many + "\"k100\": 0}"), "");
  // The same key in two objects is no duplicate.
  EXPECT_EQ(error_of(R"([{"a": 1}, {"a": 2}])"), "");
}

TEST(RigJson, UnderscoreKeysAreDropped) {
  EXPECT_EQ(read(R"({"_a": {"x": [1, {"_b": 2}]}, "b": {"_c": 3, "d": 4}, "_a": "again"})"), "{b:{d:4}}");
  // Inside a dropped value nothing is checked but the JSON itself.
  EXPECT_EQ(read(R"({"_a": {"x": 1, "x": 2}})"), "{}");
  EXPECT_EQ(error_of(R"({"_a": {"x": 1,}})"), "t.json: invalid JSON at byte 16: expected a string key, got '}'");
}

// The elements of the top-level "probes" array arrive one by one, in order, each a whole
// tree; the tree keeps the array, empty, and everything else.
TEST(RigJson, StreamsTheProbes) {
  Collect sink;
  JsonTree tree;
  const std::size_t count =
      read_json(R"({"a": 1, "probes": [{"r": [1, 2]}, 3, "s", {"_n": 1}, [{}]], "z": {"probes": [5]}})", "t.json",
                "probes", sink, tree);
  EXPECT_EQ(count, 5u);
  EXPECT_EQ(sink.indices, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(sink.texts, (std::vector<std::string>{"{r:[1,2]}", "3", "\"s\"", "{}", "[{}]"}));
  EXPECT_EQ(show(tree.root()), "{a:1,probes:[],z:{probes:[5]}}");  // only the top level streams
}

// A sink that wants no more is sent no more, but the rest is still read (and checked).
TEST(RigJson, StopsSendingWhenTheSinkSaysSo) {
  Collect sink(2);
  JsonTree tree;
  EXPECT_EQ(read_json(R"({"probes": [1, 2, 3, 4], "b": 5})", "t.json", "probes", sink, tree), 4u);
  EXPECT_EQ(sink.indices, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(show(tree.root()), "{probes:[],b:5}");
  Collect again(1);
  EXPECT_THROW(read_json(R"({"probes": [1, {"a": 1, "a": 2}, 3, ]})", "t.json", "probes", again, tree), InputError);
}

// A "probes" that is not an array, a dropped one and one not at the top level stay in the
// tree.
TEST(RigJson, OnlyATopLevelArrayStreams) {
  Collect sink;
  JsonTree tree;
  EXPECT_EQ(read_json(R"({"probes": {"a": 1}})", "t.json", "probes", sink, tree), 0u);
  EXPECT_EQ(show(tree.root()), "{probes:{a:1}}");
  EXPECT_EQ(read_json(R"([{"probes": [1]}])", "t.json", "probes", sink, tree), 0u);
  EXPECT_EQ(show(tree.root()), "[{probes:[1]}]");
  EXPECT_TRUE(sink.indices.empty());
}

TEST(RigJson, FindAndSize) {
  Collect sink;
  JsonTree tree;
  read_json(R"({"a": [1, 2, 3], "b": "x"})", "t.json", "probes", sink, tree);
  const JsonValue root = tree.root();
  ASSERT_TRUE(root.find("a").has_value());
  EXPECT_EQ(root.find("a")->size(), 3u);
  EXPECT_EQ((*root.find("a"))[2].number(), 3.0);
  EXPECT_EQ(root.find("b")->string(), "x");
  EXPECT_EQ(root.find("b")->size(), 0u);
  EXPECT_FALSE(root.find("c").has_value());
  EXPECT_FALSE(root.find("a")->find("a").has_value());  // not an object
}

}  // namespace
}  // namespace probedeform::detail
