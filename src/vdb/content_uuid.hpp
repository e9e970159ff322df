#pragma once
// OpenVDB stamps every file it writes with a random UUID (36 characters after the
// header's version numbers), so the same grids written twice differ in 30-odd bytes. We
// replace it by one derived from the rest of the file's bytes: the same content gives the
// same bytes (a frame deformed alone is byte-identical to that frame within a sequence),
// and different content still gets a different UUID, which is what OpenVDB's readers use
// it for.
#include <string>

namespace probedeform::vdb {

// Rewrites the UUID of the .vdb file open as `fd` (for reading and writing) in place.
// Throws EnvironmentError naming `path` where the system refuses; leaves a file whose
// header does not hold a UUID where expected untouched.
void stamp_content_uuid(int fd, const std::string& path);

}  // namespace probedeform::vdb
