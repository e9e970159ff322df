#pragma once
// What `deform` will do, decided before any point is read: the rig with the command
// line's overrides, and the frames with their input and output paths.
#include <string>
#include <vector>

#include "cli/deform_command.hpp"
#include "rig/rig.hpp"

namespace probedeform {

// The rig, with --blend and --weights applied. Throws InputError naming the option.
Rig load_rig_with_overrides(const DeformOptions& options);

// One frame to deform: the rig's frame, its input and its output path.
struct FrameJob {
  double frame;
  std::string input;
  std::string output;
};

// --frame / --frames and the paths' frame tokens. Throws InputError for a bad range or a
// range without a token in the output, IoError for a missing input frame.
std::vector<FrameJob> plan_frames(const DeformOptions& options);

}  // namespace probedeform
