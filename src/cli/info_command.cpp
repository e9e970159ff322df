#include "cli/info_command.hpp"

#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/point_file.hpp"
#include "pipeline/attribute_plan.hpp"
#include "pipeline/bounds.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "rig/attribute_type.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

namespace {

nlohmann::json grid_json(const vdb::GridSummary& grid) {
  nlohmann::json out = {{"name", grid.name},         {"type", grid.type},
                        {"points", grid.is_points},  {"voxel_size", grid.voxel_size},
                        {"leaves", grid.leaf_count}, {"active_voxels", grid.active_voxels}};
  if (!grid.empty) out["bounds"] = {{"min", grid.min}, {"max", grid.max}};
  if (!grid.is_points) return out;
  out["point_count"] = grid.point_count;
  out["attributes"] = nlohmann::json::array();
  for (const auto& a : grid.attributes) {
    out["attributes"].push_back(
        {{"name", a.name}, {"type", a.type}, {"codec", a.codec}, {"stride", a.stride}, {"uniform", a.uniform}});
  }
  out["groups"] = grid.groups;
  return out;
}

void print_grid(const vdb::GridSummary& grid, std::ostream& out) {
  out << "grid '" << grid.name << "': ";
  if (grid.is_points) {
    out << grid.point_count << " points";
  } else {
    out << grid.type << ", " << grid.active_voxels << " active voxels";
  }
  out << ", " << grid.leaf_count << " leaves, voxel size " << grid.voxel_size;
  if (!grid.empty) {
    out << ", bounds (" << grid.min[0] << ", " << grid.min[1] << ", " << grid.min[2] << ") to (" << grid.max[0] << ", "
        << grid.max[1] << ", " << grid.max[2] << ")";
  }
  out << '\n';
  for (const auto& a : grid.attributes) {
    out << "  attribute " << a.name << ": " << a.type << ' ' << a.codec;
    if (a.stride != 1) out << (a.stride == 0 ? ", variable length" : ", stride " + std::to_string(a.stride));
    if (a.uniform) out << ", uniform";
    out << '\n';
  }
  if (!grid.groups.empty()) {
    out << "  groups:";
    for (const auto& group : grid.groups) out << ' ' << group;
    out << '\n';
  }
}

// A mesh's faces by corner count, for the report.
struct FaceCounts {
  std::size_t faces = 0;
  std::size_t triangles = 0;
  std::size_t quads = 0;
  std::size_t other = 0;
};

FaceCounts count_faces(const io::Polygons& polygons) {
  FaceCounts counts;
  counts.faces = polygons.size();
  for (std::size_t face = 0; face < polygons.size(); ++face) {
    const std::size_t corners = polygons.corners(face);
    ++(corners == 3 ? counts.triangles : corners == 4 ? counts.quads : counts.other);
  }
  return counts;
}

// "12 (triangles 10, quads 2)", the zero counts left out.
std::string face_line(const FaceCounts& counts) {
  std::string kinds;
  const auto add = [&](std::size_t count, const char* what) {
    if (count == 0) return;
    if (!kinds.empty()) kinds += ", ";
    kinds += std::string(what) + " " + std::to_string(count);
  };
  add(counts.triangles, "triangles");
  add(counts.quads, "quads");
  add(counts.other, "other polygons");
  return std::to_string(counts.faces) + " (" + kinds + ")";
}

// How each attribute follows a deformation, as `deform` would take it with no --attribute,
// --vector or rig "attributes" (pipeline/attribute_plan.hpp): the typed ones, the splats' shape
// and colour, and the scalars carried bit for bit (positions left out: they are the points).
struct AttributeTypes {
  AttributePlan plan;
  std::vector<std::string> unchanged;
};

AttributeTypes attribute_types(const io::PointFile& file, const std::vector<io::AttributeInfo>& attributes,
                               const std::string& path) {
  AttributeTypes types;
  types.plan = plan_attributes(file, AttributeRequest{}, path);
  std::set<std::string> followed(kPositionNames.begin(), kPositionNames.end());
  for (const TypedAttribute& a : types.plan.attributes) {
    followed.insert(a.components.begin(), a.components.end());
  }
  if (const auto& splats = types.plan.splats) {
    for (const auto* list : {&splats->scale, &splats->rot, &splats->f_rest}) {
      followed.insert(list->begin(), list->end());
    }
  }
  for (const io::AttributeInfo& a : attributes) {
    if (followed.count(a.name) == 0) types.unchanged.push_back(a.name);
  }
  return types;
}

std::string sh_line(int degree) { return "Gaussian splats, SH degree " + std::to_string(degree); }

// "f_rest_0 .. f_rest_44" for a long run of numbered names, else every name.
std::string name_list(const std::vector<std::string>& names) {
  constexpr std::size_t kLongest = 4;  // runs longer than a quaternion are abbreviated
  if (names.size() > kLongest) return names.front() + " .. " + names.back();
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : " ") + name;
  return text;
}

nlohmann::json types_json(const AttributeTypes& types) {
  nlohmann::json typed = nlohmann::json::array();
  for (const TypedAttribute& a : types.plan.attributes) {
    typed.push_back({{"name", a.name}, {"type", attribute_type_name(a.type)}, {"components", a.components}});
  }
  return typed;
}

void print_types(const AttributeTypes& types, std::ostream& out) {
  const auto& splats = types.plan.splats;
  if (!types.plan.attributes.empty() || splats) out << "follows the deformation:\n";
  for (const TypedAttribute& a : types.plan.attributes) {
    out << "  " << a.name << " (" << attribute_type_name(a.type) << "): " << name_list(a.components) << '\n';
  }
  if (splats) {
    out << "  scale (splat covariance, log sigma): " << name_list(splats->scale) << '\n';
    out << "  rot (splat covariance, " << attribute_type_name(AttributeType::QuaternionWxyz)
        << "): " << name_list(splats->rot) << '\n';
    if (!splats->f_rest.empty()) {
      out << "  f_rest (spherical harmonics up to degree " << splats->degree
          << ", rotated): " << name_list(splats->f_rest) << '\n';
    }
  }
  if (!types.unchanged.empty()) {
    out << "carried unchanged:";
    for (const std::string& name : types.unchanged) out << ' ' << name;
    out << '\n';
  }
}

}  // namespace

int run_info(const std::string& path, bool json, std::ostream& out) {
  const auto file = open_point_file(path);
  const Bounds bounds = bounds_of(io::read_vec3(*file, kPositionNames));
  const auto attributes = file->attributes();
  const auto* vdb = dynamic_cast<const vdb::VdbPointFile*>(file.get());
  const FaceCounts faces = count_faces(file->polygons());
  const std::size_t indexed_normals = file->indexed_normals().host.size();
  const AttributeTypes types = attribute_types(*file, attributes, path);
  const auto& splats = types.plan.splats;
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
    report["attribute_types"] = types_json(types);
    report["unchanged"] = types.unchanged;
    if (splats) {
      report["splats"] = {{"description", sh_line(splats->degree)},
                          {"sh_degree", splats->degree},
                          {"scale", splats->scale},
                          {"rot", splats->rot},
                          {"f_rest", splats->f_rest}};
    }
    if (faces.faces != 0) {
      report["faces"] = {
          {"count", faces.faces}, {"triangles", faces.triangles}, {"quads", faces.quads}, {"other", faces.other}};
    }
    if (indexed_normals != 0) report["indexed_normals"] = indexed_normals;
    report["other"] = file->extra_content();
    if (vdb) {
      report["grids"] = nlohmann::json::array();
      for (const auto& grid : vdb->grids()) report["grids"].push_back(grid_json(grid));
    }
    // A path or a comment need not be UTF-8: such bytes print as U+FFFD rather than fail.
    out << report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return 0;
  }
  out << path << ": " << file->describe() << '\n';
  out << "points: " << file->point_count() << '\n';
  if (splats) out << sh_line(splats->degree) << '\n';
  out << "bounds: min (" << bounds.min.x() << ", " << bounds.min.y() << ", " << bounds.min.z() << ") max ("
      << bounds.max.x() << ", " << bounds.max.y() << ", " << bounds.max.z() << "), diagonal " << bounds.diagonal()
      << '\n';
  out << "attributes:";
  for (const auto& a : attributes) {
    out << ' ' << a.name << ':' << (a.is_list ? "list of " : "") << io::scalar_type_name(a.type);
  }
  out << '\n';
  print_types(types, out);
  if (faces.faces != 0) out << "faces: " << face_line(faces) << '\n';
  if (indexed_normals != 0) out << "indexed normals: " << indexed_normals << '\n';
  if (vdb) {
    for (const auto& grid : vdb->grids()) print_grid(grid, out);
  }
  for (const std::string& line : file->extra_content()) out << "other: " << line << '\n';
  return 0;
}

}  // namespace probedeform
