#pragma once
// One large buffer into an AtomicFile (util/atomic_file.hpp) after what its stream holds:
// the bytes from the first file offset of a 4 KiB block on go straight from the buffer to
// the disk (O_DIRECT), without a copy into the page cache, where the buffer's address and
// the file offset agree modulo 4 KiB, the buffer is large (8 MiB or more) and the file
// system takes direct writes; everything else, and everything where it does not, is an
// ordinary write. The atomic file's contract is unchanged: its commit() still flushes the
// file and the folder to the disk before and after the rename.
//
// Throws what AtomicFile throws for a write the system refuses (EnvironmentError "<path>:
// cannot write: No space left on device"), naming `destination`.
#include <cstddef>
#include <span>
#include <string>

#include "util/atomic_file.hpp"

namespace probedeform::io {

void write_bulk(AtomicFile& file, std::span<const std::byte> bytes, const std::string& destination);

// The block that O_DIRECT wants a buffer's address, its file offset and its length to be
// multiples of: a buffer meant for file offset F is written directly where its address is
// F modulo this.
inline constexpr std::size_t kDirectBlock = 4096;

}  // namespace probedeform::io
