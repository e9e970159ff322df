#pragma once
// The JSON of a rig file as a compact tree, read in time linear in the text: the rig
// parser's input (rig_parser.cpp). Internal to src/rig.
//
// What reading does besides building the tree (rig.md):
//  - a key given twice in one object is an error (a JSON reader would keep one of them,
//    and a rig with "radius" twice is as likely a mistake as a typo);
//  - a key that begins with '_' is dropped with its value, at any level, so that notes
//    ("_comment") never reach the parser;
//  - a number that overflows a double (1e400) is an error naming its key path;
//  - the elements of one top-level array (the rig's "probes") can be sent, one at a time
//    as each is complete, to a sink instead of into the tree: a rig of a million probes
//    is then never held whole, and each probe's tree reuses the memory of the one before.
// Errors are InputError "<source>: <key path>: <what>" or "<source>: invalid JSON at byte
// N: <what>".
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace probedeform::detail {

class JsonTree;

// One value of a JsonTree: a view, valid while the tree is unchanged.
class JsonValue {
 public:
  enum class Kind : std::uint8_t { Null, Boolean, Number, String, Array, Object };

  Kind kind() const;
  bool is_number() const { return kind() == Kind::Number; }
  bool is_string() const { return kind() == Kind::String; }
  bool is_array() const { return kind() == Kind::Array; }
  bool is_object() const { return kind() == Kind::Object; }

  double number() const;            // a Number (JSON integers too, as the nearest double)
  std::string_view string() const;  // a String
  // Arrays: the number of elements; objects: of members; 0 otherwise.
  std::size_t size() const;
  // Arrays: element `index`; objects: the value of member `index` (in file order).
  JsonValue operator[](std::size_t index) const;
  // Objects: the key of member `index`.
  std::string_view key(std::size_t index) const;
  // Objects: the value of `key` (keys are distinct), if there is one.
  std::optional<JsonValue> find(std::string_view key) const;

 private:
  friend class JsonTree;
  JsonValue(const JsonTree& tree, std::size_t node) : tree_(&tree), node_(node) {}

  const JsonTree* tree_;
  std::size_t node_;
};

class JsonTree {
 public:
  // The value read; the tree must not be empty.
  JsonValue root() const { return JsonValue(*this, 0); }
  bool empty() const { return nodes_.empty(); }
  // Empties the tree, keeping its memory for the next.
  void clear();

 private:
  friend class JsonValue;
  friend class JsonTreeBuilder;

  struct Node {
    JsonValue::Kind kind = JsonValue::Kind::Null;
    bool boolean = false;
    double number = 0.0;
    std::size_t first = 0;  // containers: children_[first ..]; strings: chars_[first ..]
    std::size_t size = 0;   // containers: children; strings: characters
  };
  struct Child {
    std::size_t node = 0;
    std::size_t key_first = 0;  // objects: the key, chars_[key_first ..]
    std::size_t key_size = 0;
  };

  std::vector<Node> nodes_;  // nodes_[0] is the root
  std::vector<Child> children_;
  std::string chars_;
};

// The accessors are inline: the parser calls them a few dozen times per probe.
inline JsonValue::Kind JsonValue::kind() const { return tree_->nodes_[node_].kind; }

inline double JsonValue::number() const { return tree_->nodes_[node_].number; }

inline std::string_view JsonValue::string() const {
  const auto& node = tree_->nodes_[node_];
  return std::string_view(tree_->chars_).substr(node.first, node.size);
}

inline std::size_t JsonValue::size() const {
  const auto& node = tree_->nodes_[node_];
  return node.kind == Kind::Array || node.kind == Kind::Object ? node.size : 0;
}

inline JsonValue JsonValue::operator[](std::size_t index) const {
  return JsonValue(*tree_, tree_->children_[tree_->nodes_[node_].first + index].node);
}

inline std::string_view JsonValue::key(std::size_t index) const {
  const auto& child = tree_->children_[tree_->nodes_[node_].first + index];
  return std::string_view(tree_->chars_).substr(child.key_first, child.key_size);
}

inline std::optional<JsonValue> JsonValue::find(std::string_view key) const {
  if (kind() != Kind::Object) return std::nullopt;
  for (std::size_t i = 0; i < size(); ++i) {
    if (this->key(i) == key) return (*this)[i];
  }
  return std::nullopt;
}

// Receives the elements of the streamed top-level array. take() returns false to be sent
// no more (they are still read, and counted, but not built).
class JsonElementSink {
 public:
  virtual bool take(JsonValue element, std::size_t index) = 0;

 protected:
  ~JsonElementSink() = default;
};

// Reads the JSON `text` into `tree` (which it clears first). If the top level is an
// object with an array member `streamed_key`, that array's elements go to `sink` instead
// of the tree, where the array stays empty. Returns the number of elements the streamed
// array had (0 if there is none). `source` names the text in messages.
std::size_t read_json(std::string_view text, std::string_view source, std::string_view streamed_key,
                      JsonElementSink& sink, JsonTree& tree);

}  // namespace probedeform::detail
