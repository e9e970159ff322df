#include "pipeline/file_plan.hpp"

#include <utility>

#include "pipeline/point_files.hpp"
#include "util/error.hpp"

namespace probedeform {

FilePlan plan_file(const io::PointFile& file, const Rig& rig, const FileOptions& options, const std::string& path) {
  FilePlan plan;
  if (rig.weights.mask) {
    if (!file.has_attribute(*rig.weights.mask)) {
      throw InputError(path + ": the rig's weights.mask names attribute '" + *rig.weights.mask +
                       "', which this file does not have");
    }
    plan.mask = *rig.weights.mask;
  }
  AttributeRequest request{rig.attributes, options.vectors, options.splats};
  for (const std::string& option : options.attributes) request.overrides.push_back(parse_attribute_option(option));
  AttributePlan typed = plan_attributes(file, request, path);
  // Vectors and the first normal go to the backends; the rest follow J and R_J.
  for (TypedAttribute& a : typed.attributes) {
    const bool triple = a.components.size() == 3;
    if (a.type == AttributeType::Vector && triple) {
      if (a.name == "v") plan.velocity = plan.vectors.size();
      plan.vectors.push_back({a.components[0], a.components[1], a.components[2]});
    } else if (a.type == AttributeType::Normal && triple && !plan.normals) {
      plan.normals = AttributeTriple{a.components[0], a.components[1], a.components[2]};
    } else {
      plan.typed.attributes.push_back(std::move(a));
    }
  }
  plan.typed.splats = std::move(typed.splats);
  if (options.write_jacobian) plan.typed.jacobian = *find_components(file, *options.write_jacobian, 9);
  if (options.velocity_from_motion && !plan.velocity) {
    throw InputError(path + ": --velocity-from-motion needs a velocity attribute (vx vy vz)");
  }
  return plan;
}

void add_written_attributes(io::PointFile& file, const FileOptions& options, const std::string& path) {
  const auto add = [&](const std::string& option, const std::string& name, std::size_t components) {
    try {
      naming_file(path, [&] { (void)file.add_float_attribute(name, components); });
    } catch (const InputError& error) {
      std::string what = error.what();
      if (what.rfind(path + ": ", 0) == 0) what.erase(0, path.size() + 2);  // named once, first
      throw InputError(path + ": " + option + ": " + what);
    }
  };
  if (options.velocity_from_motion && !find_components(file, "v", 3)) add("--velocity-from-motion", "v", 3);
  if (options.write_jacobian) add("--write-jacobian " + *options.write_jacobian, *options.write_jacobian, 9);
}

}  // namespace probedeform
