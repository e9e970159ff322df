#include "cli/deform_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <span>

#include "cli/backend.hpp"
#include "cli/bounds.hpp"
#include "cli/deform_plan.hpp"
#include "cli/mesh_deform.hpp"
#include "cli/point_attributes.hpp"
#include "cli/point_files.hpp"
#include "cli/run_stats.hpp"
#include "cli/run_summary.hpp"
#include "deform/vertex_deformer.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"
#include "util/huge_page_allocator.hpp"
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
  if (lower_extension(options.input) != lower_extension(options.output)) {
    throw InputError("-o: " + options.output + ": the output must have the input's format (" +
                     lower_extension(options.input) + ")");
  }
  (void)position_codec_option(options.position_codec, options.output);
}

// One batch of points: its rest positions and the attributes the deformer changes.
// Its buffers are reused from batch to batch.
struct Batch {
  std::size_t begin = 0, count = 0;
  HugePageVector<double> rest, mask, normals;
  std::vector<HugePageVector<double>> vectors;
};

void read_batch(const io::PointFile& file, const FilePlan& plan, std::span<const double> positions,
                std::size_t begin, std::size_t count, Batch& batch) {
  batch.begin = begin;
  batch.count = count;
  const auto rest = positions.subspan(3 * begin, 3 * count);
  batch.rest.assign(rest.begin(), rest.end());
  if (plan.mask) {
    batch.mask.resize(count);
    file.read_scalar_range(*plan.mask, begin, batch.mask);
  }
  batch.vectors.resize(plan.vectors.size());
  for (std::size_t i = 0; i < plan.vectors.size(); ++i) {
    batch.vectors[i].resize(3 * count);
    file.read_vec3_range(plan.vectors[i], begin, batch.vectors[i]);
  }
  if (plan.normals) {
    batch.normals.resize(3 * count);
    file.read_vec3_range(*plan.normals, begin, batch.normals);
  }
}

void write_batch(io::PointFile& file, const FilePlan& plan, const Batch& batch) {
  for (std::size_t i = 0; i < plan.vectors.size(); ++i) file.write_vec3_range(plan.vectors[i], batch.begin, batch.vectors[i]);
  if (plan.normals) file.write_vec3_range(*plan.normals, batch.begin, batch.normals);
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

// Deforms one batch: `deformed` (3 * count) gets the positions, and the batch's vectors and
// normals change in place.
void deform_batch(Batch& batch, std::span<double> deformed, const FilePlan& plan, const FrameMaps& maps, double fps,
                  Backend& backend) {
  PointBuffers points{batch.rest, deformed, batch.mask, {}, {}};
  for (auto& vectors : batch.vectors) points.vectors.push_back(vectors);
  if (plan.normals) points.normals.push_back(batch.normals);
  backend.deform_points(maps.frame, points);
  if (maps.before) {
    backend.add_motion_velocity(*maps.before, *maps.after, fps, batch.rest, batch.mask, batch.vectors[*plan.velocity]);
  }
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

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

// The largest distance between two deformations of the same points.
double largest_distance(std::span<const double> a, std::span<const double> b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); i += 3) {
    largest = std::max(largest, Vec3(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]).norm());
  }
  return largest;
}

// Normals shared by index (OBJ's vn) follow J^-T at the point each is first used with:
// deformed as normals of points at those points' rest positions.
void deform_indexed_normals(io::PointFile& file, const FilePlan& plan, std::span<const double> rest,
                            const DeformFrame& frame, Backend& backend) {
  io::PointFile::IndexedNormals shared = file.indexed_normals();
  if (shared.xyz.empty()) return;
  std::vector<double> hosts(shared.xyz.size()), deformed(shared.xyz.size()), mask;
  const std::vector<double> point_mask = plan.mask ? file.read_scalar(*plan.mask) : std::vector<double>{};
  if (plan.mask) mask.assign(shared.host.size(), 0.0);
  for (std::size_t k = 0; k < shared.host.size(); ++k) {
    // A normal no face uses is deformed at the origin and then put back unchanged.
    if (shared.host[k] == io::PointFile::kNoHost) continue;
    std::copy_n(rest.begin() + 3 * static_cast<std::ptrdiff_t>(shared.host[k]), 3, hosts.begin() + 3 * static_cast<std::ptrdiff_t>(k));
    if (plan.mask) mask[k] = point_mask[shared.host[k]];
  }
  std::vector<double> normals = shared.xyz;
  backend.deform_points(frame, PointBuffers{hosts, deformed, mask, {}, {normals}});
  for (std::size_t k = 0; k < shared.host.size(); ++k) {
    if (shared.host[k] == io::PointFile::kNoHost) std::copy_n(shared.xyz.begin() + 3 * k, 3, normals.begin() + 3 * k);
  }
  file.write_indexed_normals(normals);
}

struct FileDeformation {
  double largest_distance = 0.0;  // between the two backends (0 without a second)
  double diagonal = 0.0;          // of the input's bounding box, with a second backend
  double move_seconds = 0.0;      // writing the positions back: re-bucketing, in a VDB file
};

// Deforms every point of `file` batch by batch: each batch's vectors and normals are
// written back as soon as they are deformed, the positions once all are (in a VDB file
// that moves the points). With `second`, each batch is also deformed there.
// `prepared` is the backends' pipeline compile, waited for before the first batch.
FileDeformation deform_file(io::PointFile& file, const FilePlan& plan, const FrameMaps& maps, double fps, Backend& backend,
                            Backend* second, std::future<void>& prepared, Progress& progress) {
  const std::size_t n = file.point_count();
  HugePageVector<double> positions(3 * n);  // rest, then deformed in place
  file.read_vec3_range(kPositionNames, 0, positions);
  deform_indexed_normals(file, plan, positions, maps.frame, backend);
  const std::size_t batch_points = backend.batch_points();
  FileDeformation result;
  if (second) result.diagonal = bounds_of(positions).diagonal();
  {  // the batch buffers are freed before the move, which needs memory of its own
    HugePageVector<double> reference;
    Batch batch, reference_batch;
    for (std::size_t begin = 0; begin < n; begin += batch_points) {
      const std::size_t count = std::min(batch_points, n - begin);
      read_batch(file, plan, positions, begin, count, batch);
      if (second) reference_batch = batch;  // before the in-place vectors and normals change
      if (prepared.valid()) prepared.get();
      const auto deformed = std::span(positions).subspan(3 * begin, 3 * count);
      deform_batch(batch, deformed, plan, maps, fps, backend);
      if (second) {
        reference.resize(3 * count);
        deform_batch(reference_batch, reference, plan, maps, fps, *second);
        result.largest_distance = std::max(result.largest_distance, largest_distance(deformed, reference));
      }
      write_batch(file, plan, batch);
      progress.advance(count);
    }
  }
  const auto move_start = Clock::now();
  file.write_positions(std::move(positions));
  result.move_seconds = seconds_since(move_start);
  return result;
}

}  // namespace

int run_deform(const DeformOptions& options, std::ostream& log) {
  check_supported(options);
  const Rig rig = load_rig_with_overrides(options);
  const std::vector<FrameJob> jobs = plan_frames(options);
  if (needs_mesh_deformer(options, rig)) return run_mesh_deform(options, rig, jobs, log);
  // With --check the default backend does not fall back: the check needs both.
  Backend backend = options.check && !options.backend ? vulkan_for_check(options)
                                                      : Backend::choose({options.backend, options.device}, log);
  std::optional<Backend> second;
  // --check compares the chosen backend (vulkan or simd) with the CPU reference; with
  // --backend cpu, the Vulkan device with the CPU.
  if (options.check) second = backend.is_cpu() ? vulkan_for_check(options) : Backend::cpu();
  RunSummary summary("deformed");
  Progress progress(log, options.progress, jobs.size());
  const auto codec = position_codec_option(options.position_codec, options.output);
  double largest_deviation = 0.0;
  std::uint64_t decoded_bytes = 0;
  // Reading the next frame and writing the previous one overlap the deformation of this
  // one; at most one frame is being written at a time.
  // The first file's arrays are decompressed while the device pipeline compiles.
  std::future<LoadedFile> next = std::async(std::launch::async, load_timed, jobs.front().input, true);
  std::future<double> writing;  // seconds the previous frame's save took
  FrameTimes written_times;
  double written_frame = 0.0;
  // A sequence says what each frame cost as it goes; a single file only with --stats.
  const bool per_frame_lines = options.stats || jobs.size() > 1;
  auto finish_writing = [&] {
    if (!writing.valid()) return;
    written_times.write = writing.get();
    if (per_frame_lines) log << frame_stats_line(written_frame, written_times) << '\n';
  };
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const FrameJob& job = jobs[i];
    LoadedFile loaded = next.get();
    if (i + 1 < jobs.size()) next = std::async(std::launch::async, load_timed, jobs[i + 1].input, false);
    std::unique_ptr<io::PointFile> file = std::move(loaded.file);
    FrameTimes times;
    times.read = loaded.seconds;
    if (codec) dynamic_cast<vdb::VdbPointFile&>(*file).set_position_codec(*codec);
    progress.start_frame(job.frame, file->point_count());
    const auto deform_start = Clock::now();
    const FilePlan plan = plan_file(*file, rig, options, job.input);
    const FrameMaps maps = maps_of(rig, job, options);
    // The device's pipeline compile (about a second on lavapipe) overlaps reading the points.
    std::future<void> prepared = std::async(std::launch::async, [&] {
      for (Backend* b : {&backend, second ? &*second : nullptr}) {
        if (b) b->prepare(maps.frame, plan.mask.has_value(), plan.vectors.size(), plan.normals ? 1 : 0);
      }
    });
    double decompress_seconds = 0.0;  // counted as reading
    if (auto* cache = dynamic_cast<vdb::VdbPointFile*>(file.get())) {
      const auto decompress_start = Clock::now();
      cache->decompress();  // a no-op when the loader already did it
      decompress_seconds = seconds_since(decompress_start);
      times.read += decompress_seconds;
    }
    const FileDeformation deformation =
        deform_file(*file, plan, maps, rig.fps, backend, second ? &*second : nullptr, prepared, progress);
    if (second) {
      const double largest = deformation.largest_distance, diagonal = deformation.diagonal;
      largest_deviation = std::max(largest_deviation, diagonal > 0.0 ? largest / diagonal : largest);
    }
    times.move = deformation.move_seconds;
    times.deform = seconds_since(deform_start) - times.move - decompress_seconds;
    decoded_bytes = std::max(decoded_bytes, decoded_attribute_bytes(*file));
    summary.add_frame(file->point_count());
    finish_writing();
    written_times = times;
    written_frame = job.frame;
    writing = std::async(std::launch::async, [saved = std::move(file), path = job.output] {
      const auto start = Clock::now();
      saved->save(path);
      return seconds_since(start);
    });
  }
  finish_writing();
  progress.finish();
  log << summary.line() << '\n';
  if (options.stats) log << memory_stats_line(peak_resident_bytes(), decoded_bytes) << '\n';
  if (second) {
    const Backend& checked = backend.is_cpu() ? *second : backend;
    const bool passed = largest_deviation <= kCheckTolerance;
    char line[240];
    std::snprintf(line, sizeof line,
                  "probedeform: check %s: largest deviation %.3g of the bounding-box diagonal between %s "
                  "and cpu (tolerance %.0e)",
                  passed ? "passed" : "FAILED", largest_deviation, checked.description().c_str(), kCheckTolerance);
    log << line << '\n';
    if (!passed) return 1;
  }
  return 0;
}

}  // namespace probedeform
