#include "cli/info_command.hpp"

#include <nlohmann/json.hpp>

#include "cli/bounds.hpp"
#include "cli/point_attributes.hpp"
#include "io/point_file.hpp"

namespace probedeform {

int run_info(const std::string& path, bool json, std::ostream& out) {
  const auto file = io::load_point_file(path);
  const Bounds bounds = bounds_of(io::read_vec3(*file, kPositionNames));
  const auto attributes = file->attributes();
  if (json) {
    nlohmann::json report;
    report["file"] = path;
    report["format"] = file->describe();
    report["points"] = file->point_count();
    report["bounds"] = {{"min", {bounds.min.x(), bounds.min.y(), bounds.min.z()}},
                        {"max", {bounds.max.x(), bounds.max.y(), bounds.max.z()}},
                        {"diagonal", bounds.diagonal()}};
    report["attributes"] = nlohmann::json::array();
    for (const auto& a : attributes) {
      report["attributes"].push_back({{"name", a.name}, {"type", io::scalar_type_name(a.type)}, {"list", a.is_list}});
    }
    report["other"] = file->extra_content();
    out << report.dump(2) << '\n';
    return 0;
  }
  out << path << ": " << file->describe() << '\n';
  out << "points: " << file->point_count() << '\n';
  out << "bounds: min (" << bounds.min.x() << ", " << bounds.min.y() << ", " << bounds.min.z() << ") max ("
      << bounds.max.x() << ", " << bounds.max.y() << ", " << bounds.max.z() << "), diagonal " << bounds.diagonal()
      << '\n';
  out << "attributes:";
  for (const auto& a : attributes) {
    out << ' ' << a.name << ':' << (a.is_list ? "list of " : "") << io::scalar_type_name(a.type);
  }
  out << '\n';
  for (const std::string& line : file->extra_content()) out << "other: " << line << '\n';
  return 0;
}

}  // namespace probedeform
