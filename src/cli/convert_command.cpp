#include "cli/convert_command.hpp"

#include <cmath>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pipeline/converted_file.hpp"
#include "pipeline/point_files.hpp"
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
  const std::vector<std::string> lost = attributes_lost_in_conversion(*source, target, options.voxel_size.has_value());
  if (!lost.empty() && !options.drop_attributes) {
    throw InputError(options.output + ": cannot hold " + joined(lost) + " of " + options.input +
                     " (--drop-attributes converts without them)");
  }
  if (source->format() == target && target != FileFormat::Vdb) {
    source->save(options.output);  // the file as read: no copy to convert it into
  } else {
    // OpenVDB refuses some names another format allows ("orient[0]"): say which files.
    const ConversionOptions conversion{options.voxel_size, codec, options.input};
    const auto output = naming_file(
        options.output, [&] { return converted_file(*source, target, conversion); },
        "converting " + options.input + ": ");
    output->save(options.output);
  }
  // After the save, so that a failed run prints its one error line and nothing else.
  if (!lost.empty()) log << "probedeform: warning: " << options.output << ": dropped " << joined(lost) << '\n';
  log << "probedeform: converted " << source->point_count() << " points: " << options.input << " -> " << options.output
      << '\n';
  return 0;
}

}  // namespace probedeform
