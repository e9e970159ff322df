#pragma once
// Every point file format the command line reads and writes, chosen by extension: .ply,
// .xyz, .obj and .off (src/io), .vdb (src/vdb). Commands open files only through here.
#include <exception>
#include <filesystem>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "io/point_file.hpp"
#include "util/error.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

// Reads `path` by its extension (case-insensitive). Throws what io::load_point_file and
// vdb::VdbPointFile::load throw, and InputError naming `path` for what a library below
// throws (naming_file).
std::unique_ptr<io::PointFile> open_point_file(const std::filesystem::path& path);
// The same, but a .vdb file's arrays stay compressed until the caller decompresses them
// (vdb::VdbPointFile::decompress) or they are first read.
std::unique_ptr<io::PointFile> open_point_file_compressed(const std::filesystem::path& path);

[[noreturn]] void throw_naming_file(const std::filesystem::path& path, std::string_view context,
                                    const std::exception& error);

// Runs `work`, an operation on `path` (a read, a conversion into it). An exception of a
// library below, not probedeform's own (OpenVDB's RuntimeError, the standard library's),
// becomes one InputError line "<path>: <context><what it said>": such a message names no
// file, and may span lines. probedeform's errors and std::bad_alloc pass as they are.
template <typename Work>
decltype(auto) naming_file(const std::filesystem::path& path, Work&& work, std::string_view context = "") {
  try {
    return std::forward<Work>(work)();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& error) {
    throw_naming_file(path, context, error);
  }
}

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
