#include "cli/deform_plan.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "cli/frame_pattern.hpp"
#include "util/error.hpp"

namespace probedeform {

// The rig, with the command line's --blend and --weights applied.
Rig load_rig_with_overrides(const DeformOptions& options) {
  Rig rig = load_rig(options.rig);
  if (options.blend) {
    const auto mode = parse_blend_mode(*options.blend);
    if (!mode) {
      throw InputError("--blend: unknown mode '" + *options.blend +
                       "' (lie, lie-origin, se3, log3, log4, quat, dq, linear)");
    }
    rig.blend = *mode;
  }
  if (options.weights) {
    const auto falloff = parse_falloff(*options.weights);
    if (!falloff) {
      throw InputError("--weights: unknown mode '" + *options.weights + "' (inverse, cutoff, curve, harmonic)");
    }
    rig.weights.rotation.falloff = rig.weights.stretch.falloff = rig.weights.translation.falloff = *falloff;
  }
  return rig;
}

std::vector<FrameJob> plan_frames(const DeformOptions& options) {
  const FramePattern input(options.input), output(options.output);
  std::vector<double> frames;
  if (options.frames) {
    if (options.frame) throw InputError("--frame: cannot be combined with --frames");
    const auto range = parse_frame_range(*options.frames);
    if (!range) throw InputError("--frames: expected A-B with A <= B, got '" + *options.frames + "'");
    for (int f = range->first; f <= range->last; ++f) frames.push_back(f);
  } else {
    frames.push_back(options.frame.value_or(1.0));
  }
  const bool whole = std::all_of(frames.begin(), frames.end(), [](double f) { return f == std::floor(f); });
  if ((input.is_sequence() || output.is_sequence()) && !whole) {
    throw InputError("--frame: a frame sequence needs a whole frame number");
  }
  if (frames.size() > 1 && !output.is_sequence()) {
    throw InputError("-o: " + options.output + ": a frame range needs a frame token (#### or $F4) in the output path");
  }
  std::vector<FrameJob> jobs;
  for (double f : frames) {
    const int whole_frame = static_cast<int>(f);
    jobs.push_back({f, input.path_for(whole_frame), output.path_for(whole_frame)});
    if (!std::filesystem::exists(jobs.back().input)) {
      throw IoError(jobs.back().input + ": cannot open: No such file or directory");
    }
  }
  return jobs;
}

FilePlan plan_file(const io::PointFile& file, const Rig& rig, const DeformOptions& options, const std::string& path) {
  FilePlan plan;
  if (rig.weights.mask) {
    if (!file.has_attribute(*rig.weights.mask)) {
      throw InputError(path + ": the rig's weights.mask names attribute '" + *rig.weights.mask +
                       "', which this file does not have");
    }
    plan.mask = *rig.weights.mask;
  }
  for (const std::string& prefix : options.vectors) {
    const auto names = find_vector(file, prefix);
    if (!names) {
      const bool asked = prefix != "v";  // `v` is only looked for; other prefixes were asked for
      if (asked) throw InputError(path + ": --vector " + prefix + ": no attributes " + prefix + "x " + prefix + "y " + prefix + "z");
      continue;
    }
    if (prefix == "v") plan.velocity = plan.vectors.size();
    plan.vectors.push_back(*names);
  }
  if (options.velocity_from_motion && !plan.velocity) {
    throw InputError(path + ": --velocity-from-motion needs a velocity attribute (vx vy vz)");
  }
  plan.normals = find_normals(file);
  return plan;
}

}  // namespace probedeform
