#include "pipeline/point_files.hpp"

#include <algorithm>
#include <cctype>

#include "pipeline/one_line.hpp"
#include "util/error.hpp"

namespace probedeform {

std::string lower_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::optional<vdb::PositionCodec> position_codec_option(const std::optional<std::string>& name,
                                                        const std::filesystem::path& output) {
  if (!name) return std::nullopt;
  if (format_of_path(output) != io::FileFormat::Vdb) {
    throw InputError("--position-codec: only a .vdb output stores a position codec");
  }
  const auto codec = vdb::parse_position_codec(*name);
  if (!codec) throw InputError("--position-codec: unknown codec '" + *name + "'; expected null, fxpt16, fxpt8 or trnc");
  return codec;
}

io::FileFormat format_of_path(const std::filesystem::path& path) {
  const std::string extension = lower_extension(path);
  if (extension == ".ply") return io::FileFormat::Ply;
  if (extension == ".xyz") return io::FileFormat::Xyz;
  if (extension == ".vdb") return io::FileFormat::Vdb;
  if (extension == ".obj") return io::FileFormat::Obj;
  if (extension == ".off") return io::FileFormat::Off;
  if (extension.empty()) {
    throw InputError(path.string() + ": no file extension; expected .ply, .xyz, .vdb, .obj or .off");
  }
  throw InputError(path.string() + ": unknown file type '" + extension + "'; expected .ply, .xyz, .vdb, .obj or .off");
}

void throw_naming_file(const std::filesystem::path& path, std::string_view context, const std::exception& error) {
  throw InputError(path.string() + ": " + std::string(context) + foreign_message(error));
}

std::unique_ptr<io::PointFile> open_point_file(const std::filesystem::path& path) {
  // The type first, so that the message lists every format, .vdb included.
  const bool vdb = format_of_path(path) == io::FileFormat::Vdb;
  return naming_file(path, [&]() -> std::unique_ptr<io::PointFile> {
    if (vdb) return vdb::VdbPointFile::load(path);
    return io::load_point_file(path);
  });
}

std::unique_ptr<io::PointFile> open_point_file_compressed(const std::filesystem::path& path) {
  const bool vdb = format_of_path(path) == io::FileFormat::Vdb;
  return naming_file(path, [&]() -> std::unique_ptr<io::PointFile> {
    if (vdb) return vdb::VdbPointFile::load_compressed(path);
    return io::load_point_file(path);
  });
}

}  // namespace probedeform
