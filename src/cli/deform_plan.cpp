#include "cli/deform_plan.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "cli/frame_parts.hpp"
#include "io/ply.hpp"
#include "pipeline/converted_file.hpp"
#include "pipeline/frame_pattern.hpp"
#include "pipeline/point_files.hpp"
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
    for (int f : parse_frame_range(*options.frames).frames()) frames.push_back(f);
  } else {
    if (options.frame && !std::isfinite(*options.frame)) {
      throw InputError("--frame: expected a finite number, got " + std::to_string(*options.frame));
    }
    frames.push_back(options.frame.value_or(1.0));
  }
  const bool whole = std::all_of(frames.begin(), frames.end(), [](double f) { return f == std::floor(f); });
  if ((input.needs_whole_frames() || output.needs_whole_frames()) && !whole) {
    throw InputError("--frame: a frame token other than $FF needs a whole frame number");
  }
  if (frames.size() > 1 && !output.is_sequence()) {
    throw InputError("-o: " + options.output + ": a frame range needs a frame token (#### or $F4) in the output path");
  }
  if (input.has_part() != output.has_part()) {
    throw InputError("-o: " + options.output +
                     (input.has_part() ? ": the input's frames are split into parts ('*'), "
                                         "so the output needs a '*' where the part goes"
                                       : ": '*' stands for the part of a split input frame, "
                                         "and the input has none"));
  }
  const std::vector<std::string> parts =
      input.has_part() ? common_parts(input, frames) : std::vector<std::string>{std::string()};
  std::vector<FrameJob> jobs;
  for (double f : frames) {
    for (const std::string& part : parts) {
      jobs.push_back({f, input.path_for(f, part), output.path_for(f, part), part});
      if (!std::filesystem::exists(jobs.back().input)) {
        throw IoError(jobs.back().input + ": cannot open: No such file or directory");
      }
      // A wrong output path is said before any work, not when the first frame is written.
      const std::filesystem::path destination(jobs.back().output);
      std::error_code error;
      if (std::filesystem::is_directory(destination, error))
        throw InputError("-o: " + destination.string() + ": is a folder");
      const std::filesystem::path folder = destination.has_parent_path() ? destination.parent_path() : ".";
      if (!std::filesystem::is_directory(folder, error)) {
        throw InputError("-o: " + destination.string() + ": no folder " + folder.string());
      }
    }
  }
  return jobs;
}

void check_output_holds(const io::PointFile& file, const FrameJob& job) {
  const io::FileFormat target = format_of_path(job.output);
  if (file.format() == target) return;
  const std::vector<std::string> lost = attributes_lost_in_conversion(file, target, false);
  if (lost.empty()) return;
  std::string names;
  for (const std::string& name : lost) names += (names.empty() ? "" : ", ") + name;
  throw InputError("-o: " + job.output + ": cannot hold " + names + " of " + job.input +
                   " (convert --drop-attributes makes an input without them)");
}

void check_frame_headers(const std::vector<FrameJob>& jobs) {
  for (const FrameJob& job : jobs) {
    switch (format_of_path(job.input)) {
      case io::FileFormat::Ply:
        io::PlyFile::check_header(job.input);
        break;
      case io::FileFormat::Vdb:
        vdb::VdbPointFile::check_header(job.input);
        break;
      // Text formats without a length in their header: a regular file is all that can be said.
      case io::FileFormat::Xyz:
      case io::FileFormat::Obj:
      case io::FileFormat::Off:
        if (!std::filesystem::is_regular_file(job.input))
          throw IoError(job.input + ": cannot open: not a regular file");
        break;
    }
  }
}

FileOptions file_options(const DeformOptions& options) {
  return {options.vectors, options.attributes, options.splats != "off", options.velocity_from_motion,
          options.write_jacobian};
}

}  // namespace probedeform
