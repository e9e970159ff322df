#pragma once
// Frame sequences in paths (docs/cli.md#frame-sequences). Tokens stand for the frame:
//   - a run of '#' in the file name (cache.####.ply): the frame padded with zeros to the
//     run's length; '#' in a folder name is left alone;
//   - Houdini's $F, $F4 and ${F}, ${F4}, anywhere in the path: the frame, padded to the
//     digits' width ($F and ${F}: no padding);
//   - $FF and ${FF}: the frame as a number, fractional where it is ("1.5").
//   - one '*' in the file name (cache.$F4.part*.vdb): the part of a frame split into several
//     files (cli/frame_parts.hpp); path_for keeps it unless given the part. A '*' in a folder
//     name is left alone.
// Every token of a path is replaced. A '$' followed by a name or '{' that is none of these
// ($G, ${F, $F0, ${G4}) is an error naming the path and the token: a variable the shell or
// Houdini did not expand would otherwise become part of a file name.
#include <string>
#include <vector>

namespace probedeform {

class FramePattern {
 public:
  // Throws InputError "<path>: '<token>': ..." for a malformed token or a second '*'.
  explicit FramePattern(std::string path);

  // True when the path holds a frame token.
  bool is_sequence() const;
  // True when the file name holds a '*' (the part of a split frame).
  bool has_part() const;
  // True when a token needs a whole frame (all but $FF).
  bool needs_whole_frames() const;
  // The path of one frame, every token replaced, and '*' by `part` (by '*' itself without one).
  // Negative frames keep their sign before the padded digits ("-0007"). The whole-frame
  // tokens take the frame rounded.
  std::string path_for(double frame, const std::string& part = "*") const;
  const std::string& pattern() const { return path_; }

 private:
  enum class Kind { Text, Frame, FloatFrame, Part };
  struct Piece {
    Kind kind;
    std::string text;  // Kind::Text only
    int width = 1;     // Kind::Frame: the zero-padded width (1 = no padding)
  };
  std::string path_;
  std::vector<Piece> pieces_;
};

// The frames of --frames: "A", "A-B" or "A-B:STEP", whole numbers (negative ones too:
// "-5--1"), A <= B, STEP >= 1.
struct FrameRange {
  int first = 1;
  int last = 1;
  int step = 1;

  // first, first + step, ... up to last.
  std::vector<int> frames() const;
};

// The most frames one --frames range may hold: more is a typing slip, not a job.
inline constexpr long long kMaxFrames = 1'000'000;

// Throws InputError naming --frames and what is wrong with `text`.
FrameRange parse_frame_range(const std::string& text);

}  // namespace probedeform
