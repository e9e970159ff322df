#include "cli/bench_command.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <iostream>
#include <numbers>
#include <random>
#include <thread>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <tbb/info.h>

#include "cli/backend.hpp"
#include "cli/backend.hpp"
#include "cli/run_summary.hpp"
#include "deform/vertex_deformer.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

// M probes spread through the unit box, each turned up to 90 degrees, stretched up to
// ±30% and moved up to 0.2: a busy but well-behaved rig (every mode can represent it).
DeformFrame synthetic_frame(std::size_t probes, BlendMode mode, Falloff falloff, std::mt19937& random) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto vector = [&] { return Vec3(unit(random), unit(random), unit(random)); };
  DeformFrame frame;
  frame.blend = mode;
  frame.weights.rotation.falloff = frame.weights.stretch.falloff = frame.weights.translation.falloff = falloff;
  for (std::size_t i = 0; i < probes; ++i) {
    const Vec3 centre = vector();
    const Mat3 rotation = Eigen::AngleAxisd(0.5 * std::numbers::pi * unit(random), vector().normalized()).toRotationMatrix();
    const Mat3 stretch = (Vec3::Ones() + 0.3 * vector()).asDiagonal();
    const Mat4 rest = make_affine(Mat3::Identity(), centre);
    const Mat4 pose = make_affine(rotation * stretch, centre + 0.2 * vector());
    frame.probes.push_back(prepare_blend_probe(mode, parametrise(rest, pose), "probe" + std::to_string(i)));
    frame.weight_probes.push_back({centre, 0.75, 1.0});
  }
  return frame;
}

}  // namespace

int run_bench(const BenchOptions& options, std::ostream& out) {
  const auto mode = parse_blend_mode(options.blend);
  if (!mode) throw InputError("--blend: unknown mode '" + options.blend + "'");
  const auto falloff = parse_falloff(options.weights);
  if (!falloff || *falloff == Falloff::Harmonic) throw InputError("--weights: expected inverse, cutoff or curve");
  if (options.points == 0 || options.probes == 0) throw InputError("--points, --probes: must be at least 1");

  std::mt19937 random(20141112);  // the paper's conference date: any fixed seed
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<double> rest(3 * options.points), deformed(3 * options.points);
  for (double& v : rest) v = unit(random);
  const DeformFrame frame = synthetic_frame(options.probes, *mode, *falloff, random);
  Backend backend = Backend::choose({options.backend, options.device}, std::cerr);

  // Warm-up: pages in the output and, on Vulkan, compiles the pipeline.
  backend.deform_points(frame, {rest, deformed, {}, {}, {}});
  double best = 1e300;
  gpu::GpuTimings best_timings;
  for (int r = 0; r < std::max(1, options.repeats); ++r) {
    if (backend.gpu() != nullptr) backend.gpu()->reset_timings();
    const auto start = std::chrono::steady_clock::now();
    backend.deform_points(frame, {rest, deformed, {}, {}, {}});
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (seconds < best) {
      best = seconds;
      if (backend.gpu() != nullptr) best_timings = backend.gpu()->timings();
    }
  }
  const double rate = static_cast<double>(options.points) / best;
  const double dispatch_rate = static_cast<double>(options.points) / best_timings.dispatch;
  const int threads = tbb::info::default_concurrency();
  const std::string name = backend.description();
  if (options.json) {
    nlohmann::json report = {{"backend", name}, {"blend", options.blend}, {"weights", options.weights},
                             {"points", options.points}, {"probes", options.probes}, {"threads", threads},
                             {"seconds", best}, {"points_per_second", rate}};
    if (backend.is_vulkan()) {
      report["upload_seconds"] = best_timings.upload;
      report["dispatch_seconds"] = best_timings.dispatch;
      report["download_seconds"] = best_timings.download;
      report["dispatch_points_per_second"] = dispatch_rate;
    }
    out << report.dump(2) << '\n';
  } else {
    char line[400];
    std::snprintf(line, sizeof line, "%s %s %s: %zu points, %zu probes, %d threads: %.4f s, %s points/s",
                  name.c_str(), options.blend.c_str(), options.weights.c_str(), options.points,
                  options.probes, threads, best, format_rate(rate).c_str());
    out << line;
    if (backend.is_vulkan()) {
      std::snprintf(line, sizeof line, " (upload %.4f s, dispatch %.4f s = %s points/s, download %.4f s)",
                    best_timings.upload, best_timings.dispatch, format_rate(dispatch_rate).c_str(),
                    best_timings.download);
      out << line;
    }
    out << '\n';
  }
  return 0;
}

}  // namespace probedeform
