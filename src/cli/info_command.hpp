#pragma once
// `probedeform info FILE [--json]`: format, point count, attributes with their types,
// bounds, and what else the file holds (comments, other elements).
#include <ostream>
#include <string>

namespace probedeform {

int run_info(const std::string& path, bool json, std::ostream& out);

}  // namespace probedeform
