#include "cli/bench/command.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "cli/bench/limits.hpp"
#include "cli/bench/machine.hpp"
#include "cli/run_summary.hpp"
#include "cli/synthetic_cloud.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/device_list.hpp"
#include "gpu/gpu_deformer.hpp"
#include "gpu/transform_floor.hpp"
#include "io/ply.hpp"
#include "pipeline/backend.hpp"
#include "pipeline/point_attributes.hpp"
#include "util/error.hpp"
#include "util/huge_page_allocator.hpp"
#include "util/parallel_indices.hpp"
#include "util/seeded_random.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr std::uint64_t kSeed = 20141112;  // the paper's conference date: any fixed seed

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// One probe of the synthetic rig: where it rests and where it is posed.
struct SyntheticProbe {
  Mat4 rest, pose;
  Vec3 centre;
};

// M probes with centres drawn from the cloud, each turned up to 90 degrees, stretched up to
// ±30% and moved up to a fifth of its radius: a busy but well-behaved rig (every mode can
// represent it).
std::vector<SyntheticProbe> synthetic_rig(CloudShape shape, std::size_t probes, double radius) {
  std::vector<double> centres(3 * probes);
  synthetic_cloud(shape, kSeed, kProbeStream, centres);
  SeededRandom random(kSeed);
  auto unit = [&] { return random.uniform(-1.0, 1.0); };
  auto vector = [&] { return Vec3(unit(), unit(), unit()); };
  std::vector<SyntheticProbe> rig;
  rig.reserve(probes);
  for (std::size_t i = 0; i < probes; ++i) {
    const Vec3 centre(centres[3 * i], centres[3 * i + 1], centres[3 * i + 2]);
    const Mat3 rotation = Eigen::AngleAxisd(0.5 * std::numbers::pi * unit(), vector().normalized()).toRotationMatrix();
    const Mat3 stretch = (Vec3::Ones() + 0.3 * vector()).asDiagonal();
    rig.push_back({make_affine(Mat3::Identity(), centre),
                   make_affine(rotation * stretch, centre + 0.2 * radius * vector()), centre});
  }
  return rig;
}

// The "weights" phase on the host: each probe's blend data and weight data, as
// make_deform_frame prepares them from a rig.
DeformFrame prepare_frame(const std::vector<SyntheticProbe>& rig, BlendMode mode, Falloff falloff, double radius) {
  DeformFrame frame;
  frame.blend = mode;
  frame.weights.rotation.falloff = frame.weights.stretch.falloff = frame.weights.translation.falloff = falloff;
  frame.probes.resize(rig.size());
  frame.weight_probes.resize(rig.size());
  parallel_indices(rig.size(), [&](std::size_t i) {
    frame.probes[i] = prepare_blend_probe(mode, parametrise(rig[i].rest, rig[i].pose), "probe" + std::to_string(i));
    frame.weight_probes[i] = {rig[i].centre, radius, 1.0};
  });
  return frame;
}

struct IoTiming {
  double write = 0.0, read = 0.0;
};

// Writes `xyz` as a float32 binary PLY (or a .vdb, P fxpt16) into a temporary folder and reads
// it back into doubles; the folder is removed whatever happens.
IoTiming time_io(const std::string& format, std::span<const double> xyz) {
  const std::size_t n = xyz.size() / 3;
  const fs::path dir = fs::temp_directory_path() / ("probedeform-bench-" + std::to_string(getpid()));
  fs::create_directories(dir);
  struct RemoveDir {
    fs::path path;
    ~RemoveDir() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } remove_dir{dir};
  const fs::path path = dir / ("cloud." + format);

  IoTiming timing;
  Clock::time_point start = Clock::now();
  io::PlyFile ply;
  io::PlyElement& vertex = ply.add_element("vertex", n);
  for (int k = 0; k < 3; ++k) {
    std::vector<float> column(n);
    for (std::size_t i = 0; i < n; ++i) column[i] = static_cast<float>(xyz[3 * i + k]);
    vertex.add_property(kPositionNames[k], io::Column(std::move(column)));
  }
  if (format == "vdb") {
    vdb::VdbPointFile::from_points(ply, "bench", std::nullopt, vdb::PositionCodec::Fixed16)->save(path);
  } else {
    ply.save(path);
  }
  timing.write = seconds_since(start);

  start = Clock::now();
  std::vector<double> back;
  if (format == "vdb") {
    back = vdb::VdbPointFile::load(path)->read_vec3(kPositionNames);
  } else {
    back = io::PlyFile::load(path).read_vec3(kPositionNames);
  }
  timing.read = seconds_since(start);
  if (back.size() != xyz.size())
    throw IoError(path.string() + ": read back " + std::to_string(back.size() / 3) + " points");
  return timing;
}

// The options' values, checked before anything is allocated.
struct BenchSetup {
  BlendMode mode;
  Falloff falloff;
  CloudShape shape;
};

BenchSetup check_options(const BenchOptions& options, const MachineInfo& machine) {
  const auto mode = parse_blend_mode(options.blend);
  if (!mode) throw InputError("--blend: unknown mode '" + options.blend + "'");
  const auto falloff = parse_falloff(options.weights);
  if (!falloff || *falloff == Falloff::Harmonic) {
    throw InputError("--weights: expected inverse, cutoff or curve, got '" + options.weights + "'");
  }
  const auto shape = parse_cloud_shape(options.cloud);
  if (!shape) throw InputError("--cloud: expected uniform, sphere or clustered, got '" + options.cloud + "'");
  if (options.io != "none" && options.io != "ply" && options.io != "vdb") {
    throw InputError("--io: expected none, ply or vdb, got '" + options.io + "'");
  }
  if (options.points == 0) throw InputError("--points: must be at least 1");
  if (options.probes == 0) throw InputError("--probes: must be at least 1");
  if (options.repeats < 1) throw InputError("--repeats: must be at least 1");
  Backend::check_name(options.backend);
  // The cloud and its deformed copy, interleaved doubles: 48 bytes a point.
  const double needed = 48.0 * static_cast<double>(options.points);
  if (machine.memory_bytes > 0 && needed > static_cast<double>(machine.memory_bytes)) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "--points: %zu points need %.1f GiB (the cloud and its deformed copy); this machine has %.1f GiB",
                  options.points, needed / 1073741824.0, static_cast<double>(machine.memory_bytes) / 1073741824.0);
    throw InputError(text);
  }
  return {*mode, *falloff, *shape};
}

// One phase of the report: seconds, or none where the backend has no such phase.
struct Phase {
  const char* key;    // JSON key
  const char* label;  // table row
  std::optional<double> seconds;
  std::string note;
};

}  // namespace

int run_bench(const BenchOptions& options, std::ostream& out) {
  const MachineInfo machine = describe_machine();
  const BenchSetup setup = check_options(options, machine);
  Backend backend = Backend::choose({options.backend, options.device}, std::cerr);
  if (!backend.choice_note().empty()) std::cerr << backend.choice_note() << '\n';
  const std::size_t n = options.points;
  const double radius = reach_radius(setup.shape, kSeed, options.probes, kProbesInReach);

  // In huge pages, as deform's own point buffers (deform_command.cpp): grid order gathers
  // points all over the cloud, and with 4 KiB pages each was a TLB miss (simd, 1e7 points,
  // 10,000 probes: 16.6M -> 18.7M points/s).
  HugePageVector<double> rest(3 * n), deformed(3 * n);
  synthetic_cloud(setup.shape, kSeed, 0, rest);
  const std::vector<SyntheticProbe> rig = synthetic_rig(setup.shape, options.probes, radius);

  // Weights: the frame's preparation, best of the repeats (it is short).
  DeformFrame frame;
  double prepare_seconds = 1e300;
  for (int r = 0; r < options.repeats; ++r) {
    const Clock::time_point start = Clock::now();
    frame = prepare_frame(rig, setup.mode, setup.falloff, radius);
    prepare_seconds = std::min(prepare_seconds, seconds_since(start));
  }

  // Warm-up: pages in the output and, on Vulkan, compiles the pipeline.
  backend.deform_points(frame, {rest, deformed, {}, {}, {}});
  double best = 1e300;
  gpu::GpuTimings best_timings;
  for (int r = 0; r < options.repeats; ++r) {
    if (backend.gpu() != nullptr) backend.gpu()->reset_timings();
    const Clock::time_point start = Clock::now();
    backend.deform_points(frame, {rest, deformed, {}, {}, {}});
    const double seconds = seconds_since(start);
    if (seconds < best) {
      best = seconds;
      if (backend.gpu() != nullptr) best_timings = backend.gpu()->timings();
    }
  }

  std::optional<IoTiming> io;
  if (options.io != "none") io = time_io(options.io, deformed);

  // The limits, on the same cloud (the floor overwrites the deformed copy, now written out).
  const LimitTiming floor = time_affine_floor(rest, deformed, options.repeats);
  const LimitTiming copy = time_float3_copy(kRooflinePoints, options.repeats);

  const bool vulkan = backend.is_vulkan();
  // The device's own floor: one chunk through a one-matrix shader.
  std::optional<gpu::FloorTiming> device_floor;
  if (vulkan) {
    gpu::Result<gpu::FloorTiming> timing = gpu::time_transform_floor(
        backend.gpu()->device_name(), std::min(n, backend.gpu()->chunk_points()), options.repeats);
    if (timing) device_floor = timing.value();
  }
  std::string driver, api_version;
  if (vulkan) {
    for (const gpu::DeviceReport& device : gpu::list_devices().devices) {
      if (device.usable && device.name == backend.gpu()->device_name()) {
        driver = device.driver;
        api_version = device.api_version;
        break;
      }
    }
  }
  // Once per process, outside every repeat: the instance, the device and the pipeline
  // (compiled, or taken from the pipeline cache on disk).
  std::optional<gpu::GpuStartup> startup;
  std::string startup_note;
  if (vulkan) {
    startup = backend.gpu()->startup();
    char text[200];
    std::snprintf(text, sizeof text, "instance %.3f + device %.3f + pipelines %.3f s (%zu, %s)", startup->instance,
                  startup->device, startup->pipelines, startup->pipelines_created,
                  startup->cache.loaded ? "cache loaded"
                  : startup->cache.file ? "cache empty"
                                        : "no cache folder");
    startup_note = text;
  }
  const std::string kind = vulkan ? "vulkan" : backend.is_simd() ? "simd" : "cpu";
  const double io_seconds = io ? io->write + io->read : 0.0;
  const double weights_seconds = prepare_seconds + (vulkan ? best_timings.weights : 0.0);
  const double total = prepare_seconds + best + io_seconds;
  char io_note[80] = "";
  if (io) std::snprintf(io_note, sizeof io_note, "write %.4f s + read %.4f s", io->write, io->read);
  const std::vector<Phase> phases = {
      {"startup", "start-up", startup ? std::optional<double>(startup->total()) : std::nullopt, startup_note},
      {"weights", "weights", weights_seconds,
       vulkan ? "frame preparation; probe records and grid" : "frame preparation (a grid: in dispatch)"},
      {"copy_in", "copy-in", vulkan ? std::optional<double>(best_timings.upload) : std::nullopt,
       "host -> device memory"},
      {"dispatch", "dispatch", vulkan ? best_timings.dispatch : best,
       vulkan ? "device compute (timestamps)" : "the deform itself"},
      {"copy_out", "copy-out", vulkan ? std::optional<double>(best_timings.download) : std::nullopt,
       "device -> host memory"},
      {"deform", "deform call", best, vulkan ? "end to end, chunks overlapped" : "end to end"},
      {"io", io ? (options.io == "vdb" ? "I/O (vdb)" : "I/O (ply)") : "I/O",
       io ? std::optional<double>(io_seconds) : std::nullopt, io_note},
      {"total", "total", total, "weights + deform + I/O"},
  };
  const auto rate = [&](double seconds) { return static_cast<double>(n) / seconds; };
  const double memory_gib = static_cast<double>(machine.memory_bytes) / 1073741824.0;

  if (options.json) {
    nlohmann::json report = {{"backend", kind},
                             {"backend_requested", options.backend.value_or("auto")},
                             {"backend_description", backend.description()},
                             {"cloud", options.cloud},
                             {"blend", options.blend},
                             {"weights", options.weights},
                             {"points", n},
                             {"probes", options.probes},
                             {"reach_radius", radius},
                             {"repeats", options.repeats},
                             {"threads", machine.tbb_concurrency},
                             {"io", options.io},
                             {"seconds", best},
                             {"points_per_second", rate(best)}};
    nlohmann::json phase_report = nlohmann::json::object();
    for (const Phase& phase : phases) {
      phase_report[phase.key] =
          phase.seconds ? nlohmann::json{{"seconds", *phase.seconds}, {"points_per_second", rate(*phase.seconds)}}
                        : nlohmann::json(nullptr);
    }
    if (io) {
      phase_report["io"]["write_seconds"] = io->write;
      phase_report["io"]["read_seconds"] = io->read;
    }
    report["phases"] = phase_report;
    if (startup) {
      report["phases"]["startup"].update(
          {{"instance_seconds", startup->instance},
           {"device_seconds", startup->device},
           {"pipeline_cache_seconds", startup->pipeline_cache},
           {"pipeline_seconds", startup->pipelines},
           {"pipelines", startup->pipelines_created},
           {"pipeline_cache_loaded", startup->cache.loaded},
           {"pipeline_cache_file", startup->cache.file ? startup->cache.file->string() : ""}});
      report["phases"]["startup"].erase("points_per_second");  // once per process, not per point
    }
    report["limits"] = {{"floor",
                         {{"points", floor.points},
                          {"seconds", floor.seconds},
                          {"points_per_second", floor.points_per_second},
                          {"bytes_per_second", floor.bytes_per_second},
                          {"deform_over_floor", best / floor.seconds}}},
                        {"copy",
                         {{"points", copy.points},
                          {"seconds", copy.seconds},
                          {"points_per_second", copy.points_per_second},
                          {"bytes_per_second", copy.bytes_per_second}}},
                        {"device_floor", nullptr}};
    if (device_floor) {
      report["limits"]["device_floor"] = {
          {"points", device_floor->points},
          {"seconds", device_floor->seconds},
          {"points_per_second", device_floor->points_per_second},
          {"dispatch_over_floor", device_floor->points_per_second / rate(best_timings.dispatch)}};
    }
    report["machine"] = {
        {"cpu", machine.cpu},
        {"hardware_threads", machine.hardware_threads},
        {"tbb_concurrency", machine.tbb_concurrency},
        {"memory_bytes", machine.memory_bytes},
        {"build_type", machine.build_type},
        {"vulkan_device", vulkan ? nlohmann::json(backend.gpu()->device_name()) : nlohmann::json(nullptr)},
        {"vulkan_driver", vulkan ? nlohmann::json(driver) : nlohmann::json(nullptr)},
        {"vulkan_api", vulkan ? nlohmann::json(api_version) : nlohmann::json(nullptr)}};
    out << report.dump(2) << '\n';
    return 0;
  }

  char line[512];
  std::snprintf(
      line, sizeof line,
      "probedeform bench: %zu points (%s cloud), %zu probes (radius %.3g), %s blend, %s weights, best of %d\n", n,
      options.cloud.c_str(), options.probes, radius, options.blend.c_str(), options.weights.c_str(), options.repeats);
  out << line;
  std::snprintf(line, sizeof line, "machine: %s, %u hardware threads (TBB %d), %.1f GiB, %s build\n",
                machine.cpu.c_str(), machine.hardware_threads, machine.tbb_concurrency, memory_gib,
                machine.build_type.c_str());
  out << line;
  out << "backend: " << backend.description();
  if (vulkan) out << ", driver " << (driver.empty() ? "unknown" : driver) << ", Vulkan " << api_version;
  out << "\n\n";
  std::snprintf(line, sizeof line, "%-12s %10s %10s\n", "phase", "seconds", "points/s");
  out << line;
  for (const Phase& phase : phases) {
    if (phase.seconds) {
      // Start-up is once per process: a rate per point would mean nothing.
      const bool once = std::string_view(phase.key) == "startup";
      std::snprintf(line, sizeof line, "%-12s %10.4g %10s   %s\n", phase.label, *phase.seconds,
                    once ? "-" : format_rate(rate(*phase.seconds)).c_str(), phase.note.c_str());
    } else {
      std::snprintf(line, sizeof line, "%-12s %10s %10s\n", phase.label, "-", "-");
    }
    out << line;
  }
  std::snprintf(line, sizeof line, "\nlimits (floor and roofline: the CPU, %d threads):\n", machine.tbb_concurrency);
  out << line;
  std::snprintf(line, sizeof line, "%-12s %10.4g %10s   one matrix, %.1f GB/s; the deform takes %.1fx as long\n",
                "floor", floor.seconds, format_rate(floor.points_per_second).c_str(), floor.bytes_per_second / 1e9,
                best / floor.seconds);
  out << line;
  std::snprintf(line, sizeof line, "%-12s %10.4g %10s   %.1f GB/s (%zu float3 points)\n", "roofline", copy.seconds,
                format_rate(copy.points_per_second).c_str(), copy.bytes_per_second / 1e9, copy.points);
  out << line;
  if (device_floor) {
    std::snprintf(
        line, sizeof line,
        "%-12s %10.4g %10s   one matrix on the device (%zu points, timestamps); the dispatch takes %.1fx as long\n",
        "device floor", device_floor->seconds, format_rate(device_floor->points_per_second).c_str(),
        device_floor->points, device_floor->points_per_second / rate(best_timings.dispatch));
    out << line;
  }
  return 0;
}

}  // namespace probedeform
