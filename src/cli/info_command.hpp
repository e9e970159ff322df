#pragma once
// `probedeform info FILE [--json]`: format, point count, attributes with their scalar
// types, how each follows a deformation (its attribute type, as `deform` takes it with no
// overrides; Gaussian splats and their SH degree), bounds, and what else the file holds
// (comments, other elements).
#include <ostream>
#include <string>

namespace probedeform {

int run_info(const std::string& path, bool json, std::ostream& out);

}  // namespace probedeform
