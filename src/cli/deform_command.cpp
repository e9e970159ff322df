#include "cli/deform_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <span>

#include "cli/backend.hpp"
#include "cli/bounds.hpp"
#include "cli/frame_pattern.hpp"
#include "cli/point_attributes.hpp"
#include "cli/run_summary.hpp"
#include "deform/vertex_deformer.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

std::string lower_extension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

// The options that this build refuses outright, before anything is read.
void check_supported(const DeformOptions& options) {
  Backend::check_name(options.backend);
  if (options.arap) {
    throw UnsupportedError("--arap: the mesh-based (as-rigid-as-possible) deformer is not built yet");
  }
  if (options.iterations) {
    throw InputError("--iterations: only means something with --arap");
  }
  if (lower_extension(options.input) != lower_extension(options.output)) {
    throw InputError("-o: " + options.output + ": the output must have the input's format (" +
                     lower_extension(options.input) + ")");
  }
}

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

// The frames to deform, each with its input and output path.
struct FrameJob {
  double frame;
  std::string input;
  std::string output;
};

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

// Buffers for one file: the attributes the deformer reads and writes, as doubles.
struct FileBuffers {
  std::vector<double> rest, deformed, mask;
  std::vector<AttributeTriple> vector_names;
  std::vector<std::vector<double>> vectors;
  std::optional<AttributeTriple> normal_names;
  std::vector<double> normals;
  std::optional<std::size_t> velocity;  // index into vectors of `v`
};

FileBuffers read_buffers(const io::PointFile& file, const Rig& rig, const DeformOptions& options,
                         const std::string& path) {
  FileBuffers b;
  b.rest = io::read_vec3(file, kPositionNames);
  b.deformed.resize(b.rest.size());
  if (rig.weights.mask) {
    if (!file.has_attribute(*rig.weights.mask)) {
      throw InputError(path + ": the rig's weights.mask names attribute '" + *rig.weights.mask +
                       "', which this file does not have");
    }
    b.mask = file.read_scalar(*rig.weights.mask);
  }
  for (const std::string& prefix : options.vectors) {
    const auto names = find_vector(file, prefix);
    if (!names) {
      const bool asked = prefix != "v";  // `v` is only looked for; other prefixes were asked for
      if (asked) throw InputError(path + ": --vector " + prefix + ": no attributes " + prefix + "x " + prefix + "y " + prefix + "z");
      continue;
    }
    if (prefix == "v") b.velocity = b.vectors.size();
    b.vector_names.push_back(*names);
    b.vectors.push_back(io::read_vec3(file, *names));
  }
  if (options.velocity_from_motion && !b.velocity) {
    throw InputError(path + ": --velocity-from-motion needs a velocity attribute (vx vy vz)");
  }
  b.normal_names = find_normals(file);
  if (b.normal_names) b.normals = io::read_vec3(file, *b.normal_names);
  return b;
}

// Errors about probes come from the maths ("probe 'tip': ..."); say which rig they are in.
DeformFrame frame_of(const Rig& rig, double frame, const std::string& rig_path) {
  try {
    return make_deform_frame(rig, frame);
  } catch (const InputError& error) {
    throw InputError(rig_path + ": " + error.what());
  }
}

// The rig prepared for one frame: at the frame, and half a frame either side for
// --velocity-from-motion.
struct FrameMaps {
  DeformFrame frame;
  std::optional<DeformFrame> before, after;
};

FrameMaps maps_of(const Rig& rig, const FrameJob& job, const DeformOptions& options) {
  FrameMaps maps{frame_of(rig, job.frame, options.rig), std::nullopt, std::nullopt};
  if (options.velocity_from_motion) {
    maps.before = frame_of(rig, job.frame - 0.5, options.rig);
    maps.after = frame_of(rig, job.frame + 0.5, options.rig);
  }
  return maps;
}

void deform_buffers(FileBuffers& b, const FrameMaps& maps, double fps, Backend& backend, Progress& progress) {
  const DeformFrame& frame = maps.frame;
  const std::size_t n = b.rest.size() / 3;
  // Each call is one tick of the progress bar.
  const std::size_t batch = backend.batch_points();
  for (std::size_t begin = 0; begin < n; begin += batch) {
    const std::size_t count = std::min(batch, n - begin);
    auto slice = [&](auto& values, std::size_t stride) {
      return std::span(values).subspan(stride * begin, stride * count);
    };
    PointBuffers points{slice(b.rest, 3), slice(b.deformed, 3), {}, {}, {}};
    if (!b.mask.empty()) points.mask = slice(b.mask, 1);
    for (auto& vectors : b.vectors) points.vectors.push_back(slice(vectors, 3));
    if (b.normal_names) points.normals.push_back(slice(b.normals, 3));
    backend.deform_points(frame, points);
    progress.advance(count);
  }
  if (maps.before) {
    backend.add_motion_velocity(*maps.before, *maps.after, fps, b.rest, b.mask, b.vectors[*b.velocity]);
  }
}

void write_buffers(io::PointFile& file, const FileBuffers& b) {
  io::write_vec3(file, kPositionNames, b.deformed);
  for (std::size_t i = 0; i < b.vectors.size(); ++i) io::write_vec3(file, b.vector_names[i], b.vectors[i]);
  if (b.normal_names) io::write_vec3(file, *b.normal_names, b.normals);
}

// The Vulkan backend that --check compares with the CPU, or why there is none.
Backend vulkan_for_check(const DeformOptions& options) {
  gpu::Result<Backend> vulkan = Backend::vulkan(options.device);
  if (!vulkan) throw UnsupportedError("--check: compares the Vulkan backend with the CPU, and " + vulkan.reason());
  return std::move(vulkan.value());
}

// The largest distance between the two backends' positions, relative to the input's
// bounding-box diagonal (absolute where the diagonal is 0).
double deviation(const FileBuffers& a, const FileBuffers& b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.deformed.size(); i += 3) {
    const Vec3 d(a.deformed[i] - b.deformed[i], a.deformed[i + 1] - b.deformed[i + 1],
                 a.deformed[i + 2] - b.deformed[i + 2]);
    largest = std::max(largest, d.norm());
  }
  const double diagonal = bounds_of(a.rest).diagonal();
  return diagonal > 0.0 ? largest / diagonal : largest;
}

}  // namespace

int run_deform(const DeformOptions& options, std::ostream& log) {
  check_supported(options);
  const Rig rig = load_rig_with_overrides(options);
  const std::vector<FrameJob> jobs = plan_frames(options);
  // With --check the default backend does not fall back: the check needs both.
  Backend backend = options.check && !options.backend ? vulkan_for_check(options)
                                                      : Backend::choose({options.backend, options.device}, log);
  std::optional<Backend> second;
  if (options.check) second = backend.is_vulkan() ? Backend::cpu() : vulkan_for_check(options);
  RunSummary summary("deformed");
  Progress progress(log, options.progress, jobs.size());
  double largest_deviation = 0.0;
  for (const FrameJob& job : jobs) {
    auto file = io::load_point_file(job.input);
    progress.start_frame(job.frame, file->point_count());
    FileBuffers buffers = read_buffers(*file, rig, options, job.input);
    std::optional<FileBuffers> reference;
    if (second) reference = buffers;  // before the in-place vectors and normals change
    const FrameMaps maps = maps_of(rig, job, options);
    deform_buffers(buffers, maps, rig.fps, backend, progress);
    if (second) {
      Progress silent(log, false, 1);
      deform_buffers(*reference, maps, rig.fps, *second, silent);
      largest_deviation = std::max(largest_deviation, deviation(buffers, *reference));
    }
    write_buffers(*file, buffers);
    file->save(job.output);
    summary.add_frame(file->point_count());
  }
  progress.finish();
  log << summary.line() << '\n';
  if (second) {
    const Backend& vulkan = backend.is_vulkan() ? backend : *second;
    const bool passed = largest_deviation <= kCheckTolerance;
    char line[240];
    std::snprintf(line, sizeof line,
                  "probedeform: check %s: largest deviation %.3g of the bounding-box diagonal between %s "
                  "and cpu (tolerance %.0e)",
                  passed ? "passed" : "FAILED", largest_deviation, vulkan.description().c_str(), kCheckTolerance);
    log << line << '\n';
    if (!passed) return 1;
  }
  return 0;
}

}  // namespace probedeform
