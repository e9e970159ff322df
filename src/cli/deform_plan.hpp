#pragma once
// What `deform` will do, decided before any point is read: the rig with the command
// line's overrides, and the frames with their input and output paths.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "cli/deform_command.hpp"
#include "cli/point_attributes.hpp"
#include "io/point_file.hpp"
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

// What the deformer transforms in one file, by name: the rig's mask, the --vector
// attributes (`v` if the file has it), and the normals.
struct FilePlan {
  std::optional<std::string> mask;
  std::vector<AttributeTriple> vectors;
  std::optional<std::size_t> velocity;  // index into vectors of `v`
  std::optional<AttributeTriple> normals;
};

// Throws InputError naming `path` for a mask or --vector attribute the file lacks, or
// --velocity-from-motion without a velocity.
FilePlan plan_file(const io::PointFile& file, const Rig& rig, const DeformOptions& options, const std::string& path);

}  // namespace probedeform
