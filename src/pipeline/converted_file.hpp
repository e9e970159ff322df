#pragma once
// A point file in another format (`convert`, and `deform` writing another format than it
// reads), keeping each attribute in its own type:
//   - to .vdb: vdb::VdbPointFile::from_points, P in the codec asked for (else the source's
//     own codec, else fxpt16), voxels of the size asked for (else about 8 points per
//     voxel). A .vdb source is copied whole, its codec changed only when one is asked for;
//     with a voxel size its points are rebuilt into one grid of the new voxels.
//   - to .ply: io::ply_from_points (a PLY source whole; else every scalar attribute in its
//     own type). To .xyz: positions, and normals where the source has nx ny nz.
// .obj and .off are not targets: a mesh is written only in its own format.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/point_file.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

struct ConversionOptions {
  std::optional<double> voxel_size;                  // a .vdb target's voxels
  std::optional<vdb::PositionCodec> position_codec;  // a .vdb target's P codec
  std::string source_name;                           // names the source in errors
};

// The point attributes of `source` that `target` cannot carry: anything but positions and
// normals for .xyz; strings and variable-length arrays of a .vdb source for .ply, .xyz and
// a rebuilt .vdb (`new_voxels`); list properties for .vdb. A PLY's faces or a VDB's volumes
// are left behind as any format without a place for them leaves them.
std::vector<std::string> attributes_lost_in_conversion(const io::PointFile& source, io::FileFormat target,
                                                       bool new_voxels);

// `source` as a file of `target`. The same PLY or text format: a copy of the file as read,
// which keeps every byte it can. List properties a .vdb target cannot hold are left out
// (attributes_lost_in_conversion names them first). std::invalid_argument for .obj and .off.
std::unique_ptr<io::PointFile> converted_file(const io::PointFile& source, io::FileFormat target,
                                              const ConversionOptions& options);

// Saves `file` to `path` in the format of its extension: as it is where that is its own
// format (the codec asked for applied to a .vdb), else converted.
void save_in_format_of(io::PointFile& file, const std::filesystem::path& path, const ConversionOptions& options);

}  // namespace probedeform
