#include "pipeline/attribute_plan.hpp"

#include <algorithm>
#include <array>

#include "math/sh_rotation.hpp"
#include "rig/attribute_type.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

// The names Houdini gives a type by default (math/attribute_rules.hpp has the rule).
constexpr std::array<const char*, 7> kDefaultNames = {"v", "up", "accel", "force", "N", "orient", "transform"};

bool has_all(const io::PointFile& file, const std::vector<std::string>& names) {
  return std::all_of(names.begin(), names.end(), [&](const std::string& n) { return file.has_attribute(n); });
}

std::vector<std::string> numbered(const std::string& name, std::size_t count, bool brackets) {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < count; ++k) {
    names.push_back(brackets ? name + "[" + std::to_string(k) + "]" : name + "_" + std::to_string(k));
  }
  return names;
}

// Every spelling of a `count`-component attribute `name`, most specific first.
std::vector<std::vector<std::string>> spellings(const std::string& name, std::size_t count) {
  std::vector<std::vector<std::string>> all;
  if (count == 3) {
    if (name == "N") all.push_back({"nx", "ny", "nz"});
    if (name == "N") all.push_back({"normal_x", "normal_y", "normal_z"});
    all.push_back({name + "x", name + "y", name + "z"});
    all.push_back({name + "_x", name + "_y", name + "_z"});
  } else if (count == 4) {
    all.push_back({name + "_x", name + "_y", name + "_z", name + "_w"});
  } else if (count == 9 || count == 16) {
    const std::size_t side = count == 9 ? 3 : 4;
    std::vector<std::string> rows;
    for (std::size_t r = 0; r < side; ++r) {
      for (std::size_t c = 0; c < side; ++c) rows.push_back(name + "_" + std::to_string(r) + std::to_string(c));
    }
    all.push_back(std::move(rows));
  }
  all.push_back(numbered(name, count, false));
  all.push_back(numbered(name, count, true));
  return all;
}

// The components of `name` for `type`, trying each count the type takes.
std::optional<std::vector<std::string>> components_for(const io::PointFile& file, const std::string& name,
                                                       AttributeType type) {
  for (const std::size_t count : attribute_component_counts(type)) {
    auto names = find_components(file, name, count);
    if (!names) continue;
    // Spelled x y z w, stored as the type says: w first.
    if (type == AttributeType::QuaternionWxyz && names->back() == name + "_w") {
      std::rotate(names->begin(), names->end() - 1, names->end());
    }
    return names;
  }
  return std::nullopt;
}

std::string expected_spelling(const std::string& name, AttributeType type) {
  const auto counts = attribute_component_counts(type);
  std::string text;
  for (const std::size_t count : counts) {
    const auto first = spellings(name, count).front();
    if (!text.empty()) text += " or ";
    text += first.front() + " .. " + first.back();
  }
  return text;
}

std::optional<SplatAttributes> find_splats(const io::PointFile& file) {
  SplatAttributes splats{numbered("scale", 3, false), numbered("rot", 4, false), {}, 0};
  if (!has_all(file, splats.scale) || !has_all(file, splats.rot)) return std::nullopt;
  std::size_t rest = 0;
  while (file.has_attribute("f_rest_" + std::to_string(rest))) ++rest;
  const auto degree = rest % 3 == 0 ? sh_degree_of_rest_count(rest / 3) : std::nullopt;
  if (!degree) return std::nullopt;
  splats.f_rest = numbered("f_rest", rest, false);
  splats.degree = *degree;
  return splats;
}

bool is_splat_component(const SplatAttributes& splats, const std::string& name) {
  for (const auto* list : {&splats.scale, &splats.rot, &splats.f_rest}) {
    if (std::find(list->begin(), list->end(), name) != list->end()) return true;
  }
  return false;
}

}  // namespace

std::optional<std::vector<std::string>> find_components(const io::PointFile& file, const std::string& name,
                                                        std::size_t count) {
  for (auto& names : spellings(name, count)) {
    if (has_all(file, names)) return std::move(names);
  }
  return std::nullopt;
}

RigAttribute parse_attribute_option(const std::string& option) {
  const std::size_t equals = option.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw InputError("--attribute: expected NAME=TYPE, got '" + option + "'");
  }
  const std::string name = option.substr(0, equals), type_name = option.substr(equals + 1);
  const auto type = parse_attribute_type(type_name);
  if (!type) {
    throw InputError("--attribute " + option + ": unknown type '" + type_name + "' (" + attribute_type_choices() + ")");
  }
  return {name, *type};
}

AttributePlan plan_attributes(const io::PointFile& file, const AttributeRequest& request, const std::string& path) {
  // The type of each name: defaults (where the file has them), then the overrides.
  struct Wanted {
    std::string name;
    AttributeType type;
    bool asked;  // named by the rig or the command line: it must be there
  };
  std::vector<Wanted> wanted;
  const auto set = [&](const std::string& name, AttributeType type, bool asked) {
    const auto it = std::find_if(wanted.begin(), wanted.end(), [&](const Wanted& w) { return w.name == name; });
    if (it == wanted.end()) {
      wanted.push_back({name, type, asked});
    } else {
      it->type = type;
      it->asked = it->asked || asked;
    }
  };
  for (const char* name : kDefaultNames) {
    const AttributeType type = default_attribute_type(name);
    if (components_for(file, name, type)) set(name, type, false);
  }
  for (const RigAttribute& a : request.overrides) set(a.name, a.type, true);
  for (const std::string& name : request.vectors) set(name, AttributeType::Vector, true);

  AttributePlan plan;
  if (request.splats) plan.splats = find_splats(file);
  for (const Wanted& w : wanted) {
    if (w.name == "P" || w.name == "x" || w.name == "y" || w.name == "z") {
      throw InputError(path + ": attribute '" + w.name + "': the positions are deformed already; they take no type");
    }
    if (w.type == AttributeType::None) continue;
    auto components = components_for(file, w.name, w.type);
    if (!components) {
      if (!w.asked) continue;
      throw InputError(path + ": attribute '" + w.name + "' (" + std::string(attribute_type_name(w.type)) +
                       "): the file has no " + expected_spelling(w.name, w.type));
    }
    if (plan.splats && is_splat_component(*plan.splats, components->front())) {
      throw InputError(path + ": attribute '" + w.name +
                       "' is part of the Gaussian splats' shape or colour; with --splats off it can take a type");
    }
    plan.attributes.push_back({w.name, w.type, std::move(*components)});
  }
  return plan;
}

}  // namespace probedeform
