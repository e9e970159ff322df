#include "rig/attribute_type.hpp"

#include <array>

namespace probedeform {
namespace {

constexpr std::array<AttributeType, 7> kTypes = {
    AttributeType::Point,          AttributeType::Vector, AttributeType::Normal, AttributeType::QuaternionXyzw,
    AttributeType::QuaternionWxyz, AttributeType::Matrix, AttributeType::None,
};

}  // namespace

std::string_view attribute_type_name(AttributeType type) {
  switch (type) {
    case AttributeType::Point:
      return "point";
    case AttributeType::Vector:
      return "vector";
    case AttributeType::Normal:
      return "normal";
    case AttributeType::QuaternionXyzw:
      return "quaternion";
    case AttributeType::QuaternionWxyz:
      return "quaternion-wxyz";
    case AttributeType::Matrix:
      return "matrix";
    case AttributeType::None:
      return "none";
  }
  return "none";
}

std::optional<AttributeType> parse_attribute_type(std::string_view name) {
  for (const AttributeType type : kTypes) {
    if (attribute_type_name(type) == name) return type;
  }
  return std::nullopt;
}

std::span<const AttributeType> all_attribute_types() { return kTypes; }

std::string attribute_type_choices() {
  std::string choices;
  for (std::size_t i = 0; i < kTypes.size(); ++i) {
    if (i > 0) choices += (i + 1 == kTypes.size()) ? " or " : ", ";
    choices += attribute_type_name(kTypes[i]);
  }
  return choices;
}

}  // namespace probedeform
