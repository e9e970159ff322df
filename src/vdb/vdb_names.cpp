#include "vdb/vdb_names.hpp"

namespace probedeform::vdb {

namespace {

struct Spelling {
  std::string_view vector;
  std::array<std::string_view, 3> components;
};

// The vectors whose components are spelled without a separator, as in PLY.
constexpr std::array<Spelling, 3> kConventional = {{
    {"P", {"x", "y", "z"}},
    {"v", {"vx", "vy", "vz"}},
    {"N", {"nx", "ny", "nz"}},
}};

constexpr std::array<std::string_view, 3> kSuffixes = {"_x", "_y", "_z"};

}  // namespace

std::array<std::string, 3> vector_component_names(std::string_view name) {
  for (const Spelling& s : kConventional) {
    if (s.vector == name)
      return {std::string(s.components[0]), std::string(s.components[1]), std::string(s.components[2])};
  }
  const std::string base(name);
  return {base + "_x", base + "_y", base + "_z"};
}

std::array<std::string, 4> quaternion_component_names(std::string_view name) {
  const std::string base(name);
  return {base + "_x", base + "_y", base + "_z", base + "_w"};
}

std::vector<std::string> matrix_component_names(std::string_view name, unsigned size) {
  std::vector<std::string> names;
  for (unsigned row = 0; row < size; ++row) {
    for (unsigned column = 0; column < size; ++column) {
      names.push_back(std::string(name) + "_" + std::to_string(row) + std::to_string(column));
    }
  }
  return names;
}

std::string array_element_name(std::string_view name, unsigned index) {
  return std::string(name) + "_" + std::to_string(index);
}

std::optional<VectorComponent> as_vector_component(std::string_view scalar) {
  for (const Spelling& s : kConventional) {
    for (unsigned c = 0; c < 3; ++c) {
      if (s.components[c] == scalar) return VectorComponent{std::string(s.vector), c};
    }
  }
  if (scalar.size() > 2) {
    const std::string_view suffix = scalar.substr(scalar.size() - 2);
    for (unsigned c = 0; c < 3; ++c) {
      if (suffix == kSuffixes[c]) return VectorComponent{std::string(scalar.substr(0, scalar.size() - 2)), c};
    }
  }
  return std::nullopt;
}

}  // namespace probedeform::vdb
