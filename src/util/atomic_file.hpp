#pragma once
// Writes a file so that readers never see a partial one: the bytes go to a temporary file
// in the same folder, which is renamed over the target only once it is complete.
#include <filesystem>
#include <functional>
#include <ostream>

namespace probedeform {

// Calls `write` with a binary stream onto a temporary file beside `path`, then renames it
// to `path`. If `write` throws, or the stream fails, the temporary file is removed and the
// error propagates (IoError for stream failures); `path` is untouched.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write);

}  // namespace probedeform
