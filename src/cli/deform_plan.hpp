#pragma once
// What `deform` will do, decided before any point is read: the rig with the command
// line's overrides, and the frames with their input and output paths.
#include <string>
#include <vector>

#include "cli/deform_command.hpp"
#include "io/point_file.hpp"
#include "pipeline/file_plan.hpp"
#include "rig/rig.hpp"

namespace probedeform {

// The rig, with --blend and --weights applied. Throws InputError naming the option.
Rig load_rig_with_overrides(const DeformOptions& options);

// One frame to deform: the rig's frame, its input and its output path, and which part of
// the frame they are where frames are split into parts (cli/frame_parts.hpp; else empty).
struct FrameJob {
  double frame;
  std::string input;
  std::string output;
  std::string part = {};
};

// --frame / --frames and the paths' frame tokens (pipeline/frame_pattern.hpp): one job per
// frame, in the range's order; with a '*' in the paths, one per part of each frame, the
// frame's parts in order. Throws InputError for a bad range, a malformed token, a range
// without a token in the output, a '*' in one path only, or frames with different parts;
// IoError for a missing input frame.
std::vector<FrameJob> plan_frames(const DeformOptions& options);

// Reads the header of every job's input (and, where the header says how long the file must
// be, checks its length), so that a missing, foreign or truncated frame stops the run
// before anything is written. Throws what opening the file would throw, naming it.
void check_frame_headers(const std::vector<FrameJob>& jobs);

// InputError naming -o and the attributes of `file` (the input of `job`) that the output's
// format cannot hold (pipeline/converted_file.hpp), before any work on it.
void check_output_holds(const io::PointFile& file, const FrameJob& job);

// The per-file part of the options, for pipeline/file_plan.hpp and FileDeformer.
FileOptions file_options(const DeformOptions& options);

// plan_file and add_written_attributes (pipeline/file_plan.hpp) with the command line's options.
inline FilePlan plan_file(const io::PointFile& file, const Rig& rig, const DeformOptions& options,
                          const std::string& path) {
  return plan_file(file, rig, file_options(options), path);
}
inline void add_written_attributes(io::PointFile& file, const DeformOptions& options, const std::string& path) {
  add_written_attributes(file, file_options(options), path);
}

}  // namespace probedeform
