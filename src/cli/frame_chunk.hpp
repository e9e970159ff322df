#pragma once
// `deform --chunk I/N` and `--chunk-size K --chunk I`: which contiguous part of a frame list
// one farm task deforms. I is 0-based (0 to N-1), as the array ids of the job that
// `farm slurm` writes (`--array=0-N-1`): a task passes $SLURM_ARRAY_TASK_ID as it is.
#include <cstddef>
#include <optional>
#include <string>

namespace probedeform {

struct ChunkRequest {
  std::size_t index = 0;
  std::optional<std::size_t> count;  // N of "I/N"; none with --chunk-size
};

// "I/N" (0 <= I < N) or "I" (for --chunk-size); InputError naming --chunk when malformed.
ChunkRequest parse_chunk_option(const std::string& text);

// The frames [begin, end) of a list of `frames`.
struct ChunkBounds {
  std::size_t begin = 0;
  std::size_t end = 0;
};

// I/N: chunk I is frames [I*F/N, (I+1)*F/N) rounded down, so that the N chunks' lengths
// differ by one at most and tasks beyond the frames get none; with `chunk_size` K: chunk I is frames [I*K, I*K+K),
// empty past the end. InputError for I/N with a chunk size too, for I alone without one, or K == 0.
ChunkBounds chunk_bounds(std::size_t frames, const ChunkRequest& chunk, std::optional<std::size_t> chunk_size);

}  // namespace probedeform
