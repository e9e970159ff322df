#pragma once
// Frames split into parts (docs/cli.md#frames-split-into-parts): Houdini writes a big frame
// as several files, one per partition (cache.0001.part0.vdb, cache.0001.part1.vdb, ...) or
// one per wedge. A '*' in the input's file name (cache.$F4.part*.vdb) stands for the part:
// each frame's parts are the files of its folder that the name matches, '*' standing for one
// or more characters, in natural order (part2 before part10). Every frame of a job must have
// the same parts, so that a part missing from one frame (a write that never happened) is
// said before any work rather than leaving that frame short.
#include <string>
#include <vector>

#include "pipeline/frame_pattern.hpp"

namespace probedeform {

// The parts of `frame`: what '*' of `input` stands for in each matching file, in natural
// order; none where no file matches (or the folder is missing).
std::vector<std::string> frame_parts(const FramePattern& input, double frame);

// The parts every frame of `frames` has. IoError naming the pattern and the frame where a
// frame has no part at all; InputError naming the pattern, the frame and the part where a
// frame lacks a part the first frame has, or has one it has not.
std::vector<std::string> common_parts(const FramePattern& input, const std::vector<double>& frames);

// Natural order: runs of digits compare as numbers ("2" before "10"), the rest as text.
bool natural_less(const std::string& a, const std::string& b);

}  // namespace probedeform
