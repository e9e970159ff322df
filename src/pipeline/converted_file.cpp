#include "pipeline/converted_file.hpp"

#include <stdexcept>

#include "io/point_conversion.hpp"
#include "pipeline/point_files.hpp"

namespace probedeform {

namespace {

using io::FileFormat;

const vdb::VdbPointFile* as_vdb(const io::PointFile& file) { return dynamic_cast<const vdb::VdbPointFile*>(&file); }

std::vector<std::string> list_attributes(const io::PointFile& file) {
  std::vector<std::string> lists;
  for (const io::AttributeInfo& attribute : file.attributes()) {
    if (attribute.is_list) lists.push_back(attribute.name);
  }
  return lists;
}

// The codec of P in the first point grid, so that a rebuilt .vdb keeps it.
vdb::PositionCodec position_codec_of(const vdb::VdbPointFile& file) {
  for (const vdb::GridSummary& grid : file.grids()) {
    for (const vdb::AttributeSummary& attribute : grid.attributes) {
      if (attribute.name != "P") continue;
      if (const auto codec = vdb::parse_position_codec(attribute.codec)) return *codec;
    }
  }
  return vdb::PositionCodec::Fixed16;
}

std::unique_ptr<io::PointFile> vdb_from_points(const io::PointFile& source, const ConversionOptions& options) {
  const vdb::VdbPointFile* vdb_source = as_vdb(source);
  if (vdb_source && !options.voxel_size) {
    auto copy = std::make_unique<vdb::VdbPointFile>(*vdb_source);
    if (options.position_codec) copy->set_position_codec(*options.position_codec);
    return copy;
  }
  const vdb::PositionCodec chosen = options.position_codec ? *options.position_codec
                                    : vdb_source           ? position_codec_of(*vdb_source)
                                                           : vdb::PositionCodec::Fixed16;
  const std::vector<std::string> lists = list_attributes(source);
  if (lists.empty()) return vdb::VdbPointFile::from_points(source, options.source_name, options.voxel_size, chosen);
  // from_points refuses lists: convert a copy without them.
  io::PlyFile scalars = io::ply_from_points(source);
  for (const std::string& name : lists) scalars.find_element("vertex")->remove_property(name);
  return vdb::VdbPointFile::from_points(scalars, options.source_name, options.voxel_size, chosen);
}

}  // namespace

std::vector<std::string> attributes_lost_in_conversion(const io::PointFile& source, FileFormat target,
                                                       bool new_voxels) {
  const vdb::VdbPointFile* vdb_source = as_vdb(source);
  if (target == FileFormat::Vdb) {
    // from_points takes scalar attributes only; a .vdb source is copied whole unless new
    // voxels are asked for, and loses its strings and variable-length arrays then.
    if (!vdb_source) return list_attributes(source);
    return new_voxels ? vdb_source->unconvertible_attributes() : std::vector<std::string>{};
  }
  std::vector<std::string> lost = vdb_source ? vdb_source->unconvertible_attributes() : std::vector<std::string>{};
  const std::vector<std::string> scalars_lost = io::attributes_lost_in(source, target);
  lost.insert(lost.end(), scalars_lost.begin(), scalars_lost.end());
  return lost;
}

std::unique_ptr<io::PointFile> converted_file(const io::PointFile& source, FileFormat target,
                                              const ConversionOptions& options) {
  if (source.format() == target && target != FileFormat::Vdb) return source.clone();
  switch (target) {
    case FileFormat::Ply:
      return std::make_unique<io::PlyFile>(io::ply_from_points(source));
    case FileFormat::Xyz:
      return std::make_unique<io::XyzFile>(io::xyz_from_points(source));
    case FileFormat::Vdb:
      return vdb_from_points(source, options);
    case FileFormat::Obj:
    case FileFormat::Off:
      break;
  }
  throw std::invalid_argument("converted_file: meshes are written in their own format only");
}

void save_in_format_of(io::PointFile& file, const std::filesystem::path& path, const ConversionOptions& options) {
  const FileFormat target = format_of_path(path);
  if (file.format() == target) {
    auto* cache = dynamic_cast<vdb::VdbPointFile*>(&file);
    if (cache && options.position_codec) cache->set_position_codec(*options.position_codec);
    file.save(path);
    return;
  }
  // OpenVDB refuses some names another format allows ("orient[0]"): say which files.
  const auto converted = naming_file(
      path, [&] { return converted_file(file, target, options); }, "converting " + options.source_name + ": ");
  converted->save(path);
}

}  // namespace probedeform
