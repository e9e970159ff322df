#include "cli/convert_command.hpp"

#include <stdexcept>
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/point_files.hpp"
#include "io/point_conversion.hpp"
#include "util/error.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

namespace {

using io::FileFormat;

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// Only a .vdb output has voxels and a position codec; checked before anything is read.
void check_voxel_size(const ConvertOptions& options, FileFormat target) {
  if (!options.voxel_size) return;
  if (target != FileFormat::Vdb) throw InputError("--voxel-size: only a .vdb output has voxels");
  const double size = *options.voxel_size;
  if (!(std::isfinite(size) && size > 0.0)) {
    std::ostringstream text;
    text << "--voxel-size: expected a positive number, got " << size;
    throw InputError(text.str());
  }
}

const vdb::VdbPointFile* as_vdb(const io::PointFile& file) {
  return dynamic_cast<const vdb::VdbPointFile*>(&file);
}

std::vector<std::string> list_attributes(const io::PointFile& file) {
  std::vector<std::string> lists;
  for (const io::AttributeInfo& attribute : file.attributes()) {
    if (attribute.is_list) lists.push_back(attribute.name);
  }
  return lists;
}

// The attributes of `source` that its conversion into `target` cannot carry. Only point
// attributes count: a PLY's faces or a VDB's volumes are left behind as any format that
// has no place for them leaves them.
std::vector<std::string> lost_in_conversion(const io::PointFile& source, FileFormat target,
                                            const ConvertOptions& options) {
  const vdb::VdbPointFile* vdb_source = as_vdb(source);
  if (target == FileFormat::Vdb) {
    // from_points takes scalar attributes only; a .vdb input is copied whole unless
    // --voxel-size asks for new voxels, and loses its strings and variable-length arrays
    // then.
    if (!vdb_source) return list_attributes(source);
    return options.voxel_size ? vdb_source->unconvertible_attributes() : std::vector<std::string>{};
  }
  std::vector<std::string> lost =
      vdb_source ? vdb_source->unconvertible_attributes() : std::vector<std::string>{};
  const std::vector<std::string> scalars_lost = io::attributes_lost_in(source, target);
  lost.insert(lost.end(), scalars_lost.begin(), scalars_lost.end());
  return lost;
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

std::unique_ptr<io::PointFile> vdb_from_points(const io::PointFile& source,
                                               const ConvertOptions& options,
                                               std::optional<vdb::PositionCodec> codec) {
  const vdb::VdbPointFile* vdb_source = as_vdb(source);
  if (vdb_source && !options.voxel_size) {
    auto copy = std::make_unique<vdb::VdbPointFile>(*vdb_source);
    if (codec) copy->set_position_codec(*codec);
    return copy;
  }
  const vdb::PositionCodec chosen = codec        ? *codec
                                    : vdb_source ? position_codec_of(*vdb_source)
                                                 : vdb::PositionCodec::Fixed16;
  const std::vector<std::string> lists = list_attributes(source);
  if (lists.empty())
    return vdb::VdbPointFile::from_points(source, options.input, options.voxel_size, chosen);
  // from_points refuses lists, and --drop-attributes lets them go: convert a copy without them.
  io::PlyFile scalars = io::ply_from_points(source);
  for (const std::string& name : lists) scalars.find_element("vertex")->remove_property(name);
  return vdb::VdbPointFile::from_points(scalars, options.input, options.voxel_size, chosen);
}

std::unique_ptr<io::PointFile> converted(const io::PointFile& source, FileFormat target,
                                         const ConvertOptions& options,
                                         std::optional<vdb::PositionCodec> codec) {
  switch (target) {
    case FileFormat::Ply:
      return std::make_unique<io::PlyFile>(io::ply_from_points(source));
    case FileFormat::Xyz:
      return std::make_unique<io::XyzFile>(io::xyz_from_points(source));
    case FileFormat::Vdb:
      break;
    case FileFormat::Obj:
    case FileFormat::Off:
      throw std::logic_error("run_convert refuses mesh outputs");
  }
  return vdb_from_points(source, options, codec);
}

}  // namespace

int run_convert(const ConvertOptions& options, std::ostream& log) {
  // Names, types and options first, so that a mistake costs no read of a large input.
  (void)format_of_path(options.input);
  const FileFormat target = format_of_path(options.output);
  if (target == FileFormat::Obj || target == FileFormat::Off) {
    throw InputError(options.output + ": convert writes point files (.ply, .xyz, .vdb), not .obj or .off");
  }
  check_voxel_size(options, target);
  const std::optional<vdb::PositionCodec> codec = position_codec_option(options.position_codec, options.output);

  const auto source = open_point_file(options.input);
  const std::vector<std::string> lost = lost_in_conversion(*source, target, options);
  if (!lost.empty() && !options.drop_attributes) {
    throw InputError(options.output + ": cannot hold " + joined(lost) + " of " + options.input +
                     " (--drop-attributes converts without them)");
  }
  converted(*source, target, options, codec)->save(options.output);
  // After the save, so that a failed run prints its one error line and nothing else.
  if (!lost.empty())
    log << "probedeform: warning: " << options.output << ": dropped " << joined(lost) << '\n';
  log << "probedeform: converted " << source->point_count() << " points: " << options.input
      << " -> " << options.output << '\n';
  return 0;
}

}  // namespace probedeform
