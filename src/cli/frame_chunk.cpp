#include "cli/frame_chunk.hpp"

#include <algorithm>
#include <charconv>

#include "util/error.hpp"

namespace probedeform {

namespace {

std::optional<std::size_t> parse_count(const char* begin, const char* end) {
  std::size_t value = 0;
  const auto [ptr, error] = std::from_chars(begin, end, value);
  if (error != std::errc() || ptr != end || begin == end) return std::nullopt;
  return value;
}

}  // namespace

ChunkRequest parse_chunk_option(const std::string& text) {
  const std::size_t slash = text.find('/');
  const char* begin = text.data();
  const char* end = begin + text.size();
  const auto index = parse_count(begin, slash == std::string::npos ? end : begin + slash);
  std::optional<std::size_t> count;
  if (slash != std::string::npos) count = parse_count(begin + slash + 1, end);
  if (!index || (slash != std::string::npos && (!count || *count == 0))) {
    throw InputError("--chunk: expected I/N (the I-th of N chunks, I from 0 to N-1) or I with --chunk-size, got '" +
                     text + "'");
  }
  if (count && *index >= *count) {
    throw InputError("--chunk: " + text + ": I counts from 0, so it must be below N (" + std::to_string(*count) +
                     "); a 1-based array passes I-1");
  }
  return {*index, count};
}

ChunkBounds chunk_bounds(std::size_t frames, const ChunkRequest& chunk, std::optional<std::size_t> chunk_size) {
  if (chunk.count) {
    if (chunk_size) throw InputError("--chunk-size: give --chunk I (which chunk of this size), not I/N, with it");
    const std::size_t n = *chunk.count;
    return {chunk.index * frames / n, (chunk.index + 1) * frames / n};
  }
  if (!chunk_size) throw InputError("--chunk: " + std::to_string(chunk.index) + ": say I/N, or give --chunk-size K");
  if (*chunk_size == 0) throw InputError("--chunk-size: must be at least 1");
  const std::size_t begin = std::min(frames, chunk.index * *chunk_size);
  return {begin, std::min(frames, begin + *chunk_size)};
}

}  // namespace probedeform
