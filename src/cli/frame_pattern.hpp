#pragma once
// Frame sequences in paths (shared/spec/cli.md): a run of '#' (cache.####.ply) or Houdini's
// $F / $F4 stands for the zero-padded frame number.
#include <optional>
#include <string>

namespace probedeform {

struct FrameRange {
  int first = 1;
  int last = 1;
};

class FramePattern {
 public:
  explicit FramePattern(std::string path);

  // True when the path holds a frame token.
  bool is_sequence() const { return width_ > 0; }
  // The path of one frame: the token replaced by the frame number, zero-padded to the
  // token's width (#### and $F4: 4; # and $F: no padding). Negative frames keep their sign.
  std::string path_for(int frame) const;
  const std::string& pattern() const { return path_; }

 private:
  std::string path_;
  std::size_t token_begin_ = 0;
  std::size_t token_length_ = 0;
  int width_ = 0;  // 0: no token; padding width otherwise (1 = no padding)
};

// "A-B" (or a single "A") with A <= B; frames may be negative ("-5--1"). nullopt if malformed.
std::optional<FrameRange> parse_frame_range(const std::string& text);

}  // namespace probedeform
