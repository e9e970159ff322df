#pragma once
// The rig's and the command line's names for the attribute types of math.md ("Attributes
// carried by a point"): "point", "vector", "normal", "quaternion", "quaternion-wxyz",
// "matrix", "none". The type itself, and what each does, is math/attribute_rules.hpp's.
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "math/attribute_rules.hpp"

namespace probedeform {

std::string_view attribute_type_name(AttributeType type);
// The type of an exact spelling above; nothing for any other string.
std::optional<AttributeType> parse_attribute_type(std::string_view name);
std::span<const AttributeType> all_attribute_types();
// "point, vector, ..., matrix or none": for messages that list the choices.
std::string attribute_type_choices();

}  // namespace probedeform
