#include "cli/deform_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <optional>

#include "cli/deform_plan.hpp"
#include "cli/farm_task.hpp"
#include "cli/mesh_deform.hpp"
#include "cli/run_stats.hpp"
#include "cli/run_summary.hpp"
#include "cli/warning_log.hpp"
#include "pipeline/backend.hpp"
#include "pipeline/converted_file.hpp"
#include "pipeline/file_deformer.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

namespace {

// The options that this build refuses outright, before anything is read.
void check_supported(const DeformOptions& options) {
  Backend::check_name(options.backend);
  if (!options.arap) {
    if (options.iterations) throw InputError("--iterations: only means something with --arap");
    if (options.stiffness) throw InputError("--stiffness: only means something with --arap");
    if (!options.stiffness_from.empty()) throw InputError("--stiffness-from: only means something with --arap");
    if (options.constraint_weight) throw InputError("--constraint-weight: only means something with --arap");
  }
  // Point files convert into one another; a mesh format is written from its own only.
  const io::FileFormat input = format_of_path(options.input), output = format_of_path(options.output);
  const auto is_mesh_format = [](io::FileFormat f) { return f == io::FileFormat::Obj || f == io::FileFormat::Off; };
  if (input != output && is_mesh_format(output)) {
    throw InputError("-o: " + options.output + ": a " + lower_extension(options.output) + " output needs a " +
                     lower_extension(options.output) + " input (other outputs: .ply, .xyz, .vdb)");
  }
  (void)position_codec_option(options.position_codec, options.output);
  if (options.splats && *options.splats != "auto" && *options.splats != "off") {
    throw InputError("--splats: expected auto or off, got '" + *options.splats + "'");
  }
  for (const std::string& option : options.attributes) (void)parse_attribute_option(option);
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

struct LoadedFile {
  std::unique_ptr<io::PointFile> file;
  double seconds = 0.0;
};

// `compressed`: a .vdb file's arrays are left for the caller to decompress.
LoadedFile load_timed(const std::string& path, bool compressed) {
  const auto start = Clock::now();
  LoadedFile loaded{compressed ? open_point_file_compressed(path) : open_point_file(path), 0.0};
  loaded.seconds = seconds_since(start);
  return loaded;
}

// The Vulkan backend that --check compares with the CPU, or why there is none.
Backend vulkan_for_check(const DeformOptions& options) {
  gpu::Result<Backend> vulkan = Backend::vulkan(options.device);
  if (!vulkan) throw UnsupportedError("--check: compares the Vulkan backend with the CPU, and " + vulkan.reason());
  return std::move(vulkan.value());
}

// A sequence that stops at a frame: the error, and which frames are complete on disk
// (each was written whole, or not at all). The same error type, so the exit status holds.
[[noreturn]] void rethrow_with_frames_written(const Error& error, const std::vector<FrameJob>& jobs,
                                              std::size_t written) {
  const auto range = [&](std::size_t first, std::size_t last) {
    char text[64];
    if (first == last) {
      std::snprintf(text, sizeof text, "frame %g", jobs[first].frame);
    } else {
      std::snprintf(text, sizeof text, "frames %g-%g", jobs[first].frame, jobs[last].frame);
    }
    return std::string(text);
  };
  const std::string message = std::string(error.what()) + "; " +
                              (written == 0 ? std::string("no frame was written")
                                            : range(0, written - 1) + (written == 1 ? " was" : " were") + " written, " +
                                                  range(written, jobs.size() - 1) + " not");
  if (dynamic_cast<const EnvironmentError*>(&error)) throw EnvironmentError(message);
  if (dynamic_cast<const UnsupportedError*>(&error)) throw UnsupportedError(message);
  if (dynamic_cast<const IoError*>(&error)) throw IoError(message);
  throw InputError(message);
}

// The check line of the log, and the report's: the positions, then every deformed attribute.
CheckResult check_result(double largest_deviation, const Backend& backend, const Backend& second,
                         const AttributeCheck& attributes) {
  const Backend& checked = backend.is_cpu() ? second : backend;
  CheckResult result{largest_deviation <= kCheckTolerance, largest_deviation, kCheckTolerance, checked.description(),
                     attributes.deviations()};
  for (const AttributeDeviation& a : result.attributes) result.passed = result.passed && a.deviation <= kCheckTolerance;
  return result;
}

std::string check_line(const CheckResult& check) {
  char line[240];
  std::snprintf(line, sizeof line,
                "probedeform: check %s: largest deviation %.3g of the bounding-box diagonal between %s "
                "and cpu (tolerance %.0e)",
                check.passed ? "passed" : "FAILED", check.largest_deviation, check.compared.c_str(), check.tolerance);
  std::string text = line;
  // The attribute that deviates most (by its own measure), and the point where it does.
  const AttributeDeviation* worst = nullptr;
  for (const AttributeDeviation& a : check.attributes) {
    if (worst == nullptr || a.deviation > worst->deviation || std::isnan(a.deviation)) worst = &a;
  }
  if (worst != nullptr) {
    std::snprintf(line, sizeof line, "; %zu attribute%s, the largest deviation %.3g %s: %s at point %zu",
                  check.attributes.size(), check.attributes.size() == 1 ? "" : "s", worst->deviation,
                  check_measure_unit(worst->measure), worst->attribute.c_str(), worst->point);
    text += line;
  }
  return text;
}

std::string backend_name(const Backend& backend) {
  return backend.is_vulkan() ? "vulkan" : backend.is_simd() ? "simd" : "cpu";
}

// The vertex deformer's frame loop: every job on `backend`, `report` filled as it goes.
int deform_points(const DeformOptions& options, const Rig& rig, const std::vector<FrameJob>& jobs, std::ostream& log,
                  RunSummary& summary, RunReport& report, FarmTask& task) {
  // Reading the next frame and writing the previous one overlap the deformation of this
  // one; at most one frame is being written at a time. The first file's arrays are
  // decompressed while the backend is chosen (auto probes for a Vulkan device) and the
  // device pipeline compiles.
  std::future<LoadedFile> next = std::async(std::launch::async, load_timed, jobs.front().input, true);
  Backend backend = Backend::choose({options.backend, options.device}, log);
  report.deformer = "points";
  report.backend = backend_name(backend);
  report.backend_description = backend.description();
  std::optional<Backend> second;
  // --check compares the chosen backend (vulkan or simd) with the CPU reference; with
  // --backend cpu, the Vulkan device with the CPU.
  if (options.check) second = backend.is_cpu() ? vulkan_for_check(options) : Backend::cpu();
  const FileDeformer deformer(rig, options.rig, file_options(options));
  // A sequence of one input: its rest positions and mask stay on a Vulkan device from frame
  // to frame (KeptInput), and each frame sends its probe records.
  std::optional<KeptInput> kept;
  const auto same_input = [&](const FrameJob& job) { return job.input == jobs.front().input; };
  if (jobs.size() > 1 && std::all_of(jobs.begin(), jobs.end(), same_input)) kept.emplace();
  Progress progress(log, options.progress, jobs.size());
  const auto codec = position_codec_option(options.position_codec, options.output);
  double largest_deviation = 0.0;
  AttributeCheck attribute_check;  // every frame's
  std::uint64_t decoded_bytes = 0;
  std::future<double> writing;  // seconds the previous frame's save took
  FrameTimes written_times;
  double written_frame = 0.0;
  std::size_t written_points = 0;  // of the frame being written, as read
  std::vector<std::string> written_attributes;
  std::size_t frames_written = 0;  // jobs[0, frames_written) are complete on disk
  auto finish_writing = [&] {
    if (!writing.valid()) return;
    written_times.write = writing.get();
    report.outputs.push_back(jobs[frames_written].output);
    const FrameTimes& t = written_times;
    task.frame_written(jobs[frames_written], written_points, std::move(written_attributes),
                       t.read + t.deform + t.move + t.write, backend.description());
    ++frames_written;
    if (options.stats) log << frame_stats_line(written_frame, written_times) << '\n';
  };
  try {
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const FrameJob& job = jobs[i];
      LoadedFile loaded = next.get();
      if (i + 1 < jobs.size()) next = std::async(std::launch::async, load_timed, jobs[i + 1].input, false);
      std::unique_ptr<io::PointFile> file = std::move(loaded.file);
      task.frame_started(job);
      const std::size_t points = file->point_count();
      std::vector<std::string> attributes;
      for (const io::AttributeInfo& a : file->attributes()) attributes.push_back(a.name);
      FrameTimes times;
      times.read = loaded.seconds;
      check_output_holds(*file, job);
      // A .vdb kept as .vdb takes the codec before its points move; a conversion at the save.
      const bool converts = file->format() != format_of_path(job.output);
      if (codec && !converts) dynamic_cast<vdb::VdbPointFile&>(*file).set_position_codec(*codec);
      progress.start_frame(job.frame, file->point_count());
      const auto deform_start = Clock::now();
      const FilePlan plan = deformer.plan(*file, job.input);
      if (i == 0) {
        for (const std::string& note : FileDeformer::notes(plan, backend, job.input)) log << note << '\n';
      }
      const FileDeformation deformation = deformer.deform(
          *file, plan, job.frame, job.input, backend, second ? &*second : nullptr,
          [&](std::size_t count) { progress.advance(count); }, kept ? &*kept : nullptr);
      if (!deformation.isolated_warning.empty())
        log << "probedeform: warning: " << deformation.isolated_warning << '\n';
      if (second) {
        const double largest = deformation.largest_distance, diagonal = deformation.diagonal;
        largest_deviation = std::max(largest_deviation, diagonal > 0.0 ? largest / diagonal : largest);
        attribute_check.merge(deformation.attributes);
      }
      times.read += deformation.decompress_seconds;  // counted as reading
      times.move = deformation.move_seconds;
      times.deform = seconds_since(deform_start) - times.move - deformation.decompress_seconds;
      decoded_bytes = std::max(decoded_bytes, decoded_attribute_bytes(*file));
      summary.add_frame(file->point_count());
      finish_writing();
      written_times = times;
      written_frame = job.frame;
      written_points = points;
      written_attributes = std::move(attributes);
      // In the input's format, or converted into the output's (the conversion is counted as writing).
      writing = std::async(std::launch::async, [saved = std::move(file), job, codec = converts ? codec : std::nullopt] {
        const auto start = Clock::now();
        save_in_format_of(*saved, job.output, ConversionOptions{std::nullopt, codec, job.input});
        return seconds_since(start);
      });
    }
    finish_writing();
  } catch (const Error& error) {
    // The frame being written when another failed may still complete: wait for it, so the
    // message can say exactly which frames are on disk (its own error, if any, is the
    // lesser news: it is counted as not written).
    if (jobs.size() > 1) {
      try {
        finish_writing();
      } catch (const Error&) {
      }
    }
    if (frames_written < jobs.size()) task.frame_failed(jobs[frames_written], error);
    if (jobs.size() == 1) throw;
    rethrow_with_frames_written(error, jobs, frames_written);
  }
  progress.finish();
  if (backend.gpu() != nullptr) report.gpu = backend.gpu()->timings();
  if (options.stats) {
    log << memory_stats_line(peak_resident_bytes(), decoded_bytes) << '\n';
    if (report.gpu) log << gpu_stats_line(*report.gpu) << '\n';
  }
  if (second) report.check = check_result(largest_deviation, backend, *second, attribute_check);
  return report.check && !report.check->passed ? 1 : 0;
}

}  // namespace

int run_deform(const DeformOptions& options, std::ostream& log, std::ostream& out) {
  check_supported(options);
  const Rig rig = load_rig_with_overrides(options);
  const bool mesh = needs_mesh_deformer(options, rig);
  if (mesh && options.manifest) {
    throw InputError(
        "--manifest: records the point deformer's frames; the mesh deformer's (--arap, .obj, .off) not yet");
  }
  FarmTask task(options, plan_frames(options), log);
  task.check_headers();
  const std::vector<FrameJob>& jobs = task.jobs();
  WarningLog warnings(log);
  RunSummary summary("deformed");
  RunReport report;
  const int status = jobs.empty() ? 0
                     : mesh       ? run_mesh_deform(options, rig, jobs, warnings, summary, report)
                                  : deform_points(options, rig, jobs, warnings, summary, report, task);
  report.warnings = warnings.warnings();
  if (options.json) {
    out << summary_json(summary, report) << '\n';
  } else {
    log << summary.line() << '\n';
    if (report.check) log << check_line(*report.check) << '\n';
  }
  return status;
}

}  // namespace probedeform
