#include <string>
#include <utility>
#include <vector>

#include "api/handles.hpp"
#include "pipeline/converted_file.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "util/error.hpp"

namespace probedeform::api {

namespace {

std::string format_name(io::FileFormat format) {
  switch (format) {
    case io::FileFormat::Ply:
      return "ply";
    case io::FileFormat::Xyz:
      return "xyz";
    case io::FileFormat::Vdb:
      return "vdb";
    case io::FileFormat::Obj:
      return "obj";
    case io::FileFormat::Off:
      return "off";
  }
  return "";
}

// InputError naming `path` where `target` cannot hold all of `source`.
void check_convertible(const io::PointFile& source, io::FileFormat target, const std::string& path) {
  if (target == io::FileFormat::Obj || target == io::FileFormat::Off) {
    throw InputError(path + ": " + format_name(target) + " is written only from a file read as " + format_name(target));
  }
  const std::vector<std::string> lost = attributes_lost_in_conversion(source, target, false);
  if (lost.empty()) return;
  std::string names;
  for (const std::string& name : lost) names += (names.empty() ? "" : ", ") + name;
  throw InputError(path + ": " + format_name(target) + " cannot hold attribute(s) " + names);
}

}  // namespace

Points::Points(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Points::Points(Points&&) noexcept = default;
Points& Points::operator=(Points&&) noexcept = default;
Points::~Points() = default;

std::size_t Points::point_count() const { return impl_->file->point_count(); }

std::vector<double> Points::positions() const { return impl_->file->read_vec3(kPositionNames); }

std::vector<std::string> Points::attribute_names() const {
  std::vector<std::string> names;
  for (const io::AttributeInfo& info : impl_->file->attributes()) names.push_back(info.name);
  return names;
}

std::vector<double> Points::attribute(const std::string& name) const {
  return naming_file(impl_->path, [&] { return impl_->file->read_scalar(name); });
}

std::string Points::format() const { return format_name(impl_->file->format()); }

const std::string& Points::path() const { return impl_->path; }

Points load_points(const std::string& path) {
  return Points(std::make_unique<Points::Impl>(Points::Impl{open_point_file(path), path}));
}

void save_points(const Points& points, const std::string& path) {
  const io::PointFile& file = *points.impl().file;
  const io::FileFormat target = format_of_path(path);
  if (target == file.format()) {
    naming_file(path, [&] { file.save(path); });
    return;
  }
  check_convertible(file, target, path);
  naming_file(path, [&] { converted_file(file, target, {std::nullopt, std::nullopt, points.path()})->save(path); });
}

}  // namespace probedeform::api
