#pragma once
// `probedeform convert IN OUT [--voxel-size S] [--position-codec C] [--drop-attributes]`:
// a point file into another format (.ply, .xyz, .vdb, by extension; the same format too).
//
//   - To .vdb: vdb::VdbPointFile::from_points, P stored in --position-codec (default
//     fxpt16), voxels of --voxel-size (default: about 8 points per voxel). A .vdb input
//     is copied whole, its codec changed only when --position-codec is given; with
//     --voxel-size its points are rebuilt into one grid of the new voxels (its volumes and
//     string attributes are then lost, see below).
//   - To .ply: io::ply_from_points (a PLY input whole; else every scalar attribute in its
//     own type).
//   - To .xyz: positions, and normals where the input has nx ny nz.
// An attribute the output cannot hold (anything but positions and normals for .xyz;
// strings and variable-length arrays of a .vdb input for .ply and .xyz; PLY list
// properties for .vdb) is an error naming them, unless --drop-attributes is given: then
// one warning line on `log` names what was dropped. Ends with a summary line on `log`.
#include <optional>
#include <ostream>
#include <string>

namespace probedeform {

struct ConvertOptions {
  std::string input;
  std::string output;
  std::optional<double> voxel_size;           // .vdb output only; > 0 and finite
  std::optional<std::string> position_codec;  // .vdb output only: null, fxpt16, fxpt8, trnc
  bool drop_attributes = false;
};

// Runs the command; returns the exit status (0). Throws probedeform::Error for bad input
// and bad options, before anything is written.
int run_convert(const ConvertOptions& options, std::ostream& log);

}  // namespace probedeform
