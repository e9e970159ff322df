#pragma once
// What a .vdb file's header says about its grids, read strictly before OpenVDB reads the
// file. Internal to src/vdb.
//
// OpenVDB reads its header with unchecked stream reads: a file cut inside the header read
// as an empty cache, and a length field cut in half (a string, a metadata value) made it
// allocate gigabytes and read on for seconds. So every field up to each grid's tree is
// read here with its size checked against the bytes that remain:
//
//   magic, file version, library version, offsets flag, UUID      the header
//   file metadata: count, then per entry name, type, value        (sizes checked)
//   grid count, then per grid: descriptor (name, type, instance parent, grid, block and
//   end positions), at its grid position the compression flags, the grid's metadata
//   and its transform's type; the next descriptor is at the end position.
//
// The trees themselves (topology and attribute arrays) are OpenVDB's to read; a file whose
// descriptors all lie within it has all its grids' bytes.
#include <filesystem>
#include <string>
#include <vector>

namespace probedeform::vdb {

struct VdbFileLayout {
  std::vector<std::string> names;  // grid names in the order they are stored
};

// Throws InputError "<path>: truncated: ..." where the file ends before what its header
// describes, "<path>: corrupt: ..." where the header contradicts itself (positions out of
// order, bytes after the last grid, a metadata size that is not its type's), and for a
// file format older than 222 (before OpenVDB 3 and point caches) or newer than this
// OpenVDB's. Returns an incomplete layout, for OpenVDB to judge, for a file without the
// magic (OpenVDB says "not a VDB file") or written to a stream (no grid positions):
// without names.
VdbFileLayout read_vdb_file_layout(const std::filesystem::path& path);

}  // namespace probedeform::vdb
