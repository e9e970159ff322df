#include "pipeline/point_attributes.hpp"

namespace probedeform {

namespace {

std::optional<AttributeTriple> find_triple(const io::PointFile& file, const std::vector<AttributeTriple>& spellings) {
  for (const AttributeTriple& names : spellings) {
    if (file.has_attribute(names[0]) && file.has_attribute(names[1]) && file.has_attribute(names[2])) {
      return names;
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<AttributeTriple> find_vector(const io::PointFile& file, const std::string& prefix) {
  return find_triple(file, {{prefix + "x", prefix + "y", prefix + "z"}, {prefix + "_x", prefix + "_y", prefix + "_z"}});
}

std::optional<AttributeTriple> find_normals(const io::PointFile& file) {
  return find_triple(file, {{"nx", "ny", "nz"}, {"normal_x", "normal_y", "normal_z"}});
}

}  // namespace probedeform
