#pragma once
// Every point file format the command line reads and writes, chosen by extension: .ply,
// .xyz, .obj and .off (src/io), .vdb (src/vdb). Commands open files only through here.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "io/point_file.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

// Reads `path` by its extension (case-insensitive). Throws what io::load_point_file and
// vdb::VdbPointFile::load throw.
std::unique_ptr<io::PointFile> open_point_file(const std::filesystem::path& path);
// The same, but a .vdb file's arrays stay compressed until the caller decompresses them
// (vdb::VdbPointFile::decompress) or they are first read.
std::unique_ptr<io::PointFile> open_point_file_compressed(const std::filesystem::path& path);

// The extension of `path`, lower-cased (".vdb"), or "" without one.
std::string lower_extension(const std::filesystem::path& path);

// The --position-codec option of a command writing `output`: none, or the codec named, which
// only a .vdb output has. InputError naming --position-codec otherwise.
std::optional<vdb::PositionCodec> position_codec_option(const std::optional<std::string>& name,
                                                        const std::filesystem::path& output);

// The format an extension names (.ply, .xyz, .vdb, .obj, .off, case-insensitive), or InputError
// "<path>: unknown file type ..." naming `path`.
io::FileFormat format_of_path(const std::filesystem::path& path);

}  // namespace probedeform
