// probedeform: deform point clouds with probes (Kaji & Liu 2014). The command line of
// docs/cli.md. Exit status: 0 done; 1 a check failed; 2 bad usage or bad input; 3 a fault of
// the environment (full disk, I/O error); each error one line
// "probedeform: error: <file or option>: <what is wrong>" on stderr. SIGINT, SIGTERM and
// SIGHUP remove the temporary files and exit 130, 143 and 129.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/bench/command.hpp"
#include "cli/compare_command.hpp"
#include "cli/convert_command.hpp"
#include "cli/deform_command.hpp"
#include "cli/devices_command.hpp"
#include "cli/edit/command.hpp"
#include "cli/farm_command.hpp"
#include "cli/info_command.hpp"
#include "cli/manifest_command.hpp"
#include "cli/render/command.hpp"
#include "cli/usage_message.hpp"
#include "pipeline/one_line.hpp"
#include "util/error.hpp"
#include "util/signal_cleanup.hpp"

namespace {

constexpr int kBadInput = 2;
constexpr int kEnvironmentFault = 3;

int report_error(const std::string& message, int status = kBadInput) {
  std::cerr << "probedeform: error: " << probedeform::one_line(message) << '\n';
  return status;
}

// What a command printed must have reached its reader: `info --json > /dev/full` fails.
int checked_stdout(int status) {
  errno = 0;
  std::cout.flush();
  const bool written = static_cast<bool>(std::cout) && std::fflush(stdout) == 0;
  if (written) return status;
  return report_error(std::string("standard output: cannot write: ") + std::strerror(errno != 0 ? errno : EIO),
                      kEnvironmentFault);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace probedeform;
  install_signal_cleanup();
  CLI::App app{"probedeform: deform point clouds and meshes with probes (Kaji & Liu 2014)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "probedeform 0.1.0");

  DeformOptions deform;
  auto* deform_command = app.add_subcommand("deform", "Deform INPUT with the probes of RIG, into OUTPUT");
  deform_command->add_option("rig", deform.rig, "Rig file (JSON, docs/rig.md)")->required();
  deform_command
      ->add_option(
          "input", deform.input,
          "Input points or mesh (.ply, .xyz, .vdb, .obj, .off); a frame token (####, $F4, ${F4}, $FF) for a sequence")
      ->required();
  deform_command
      ->add_option("-o,--output", deform.output,
                   "Output file (.ply, .xyz or .vdb from any point input; .obj and .off from their own format); a "
                   "frame token for a sequence")
      ->required();
  deform_command->add_option("--backend", deform.backend,
                             "auto (default: a Vulkan GPU where there is one, else simd), vulkan (any Vulkan device, "
                             "lavapipe included), simd (native float on the CPU's vector units) or cpu (the "
                             "double-precision reference)");
  deform_command->add_option("--device", deform.device, "Vulkan device: index or part of the name (see `devices`)");
  auto* frame_option = deform_command->add_option("--frame", deform.frame,
                                                  "Frame to evaluate the rig at (default 1; fractional allowed)");
  deform_command
      ->add_option("--frames", deform.frames, "Frames A-B[:STEP] of a sequence (every STEP-th frame from A to B)")
      ->excludes(frame_option);
  deform_command->add_option("--blend", deform.blend, "Blend mode: lie, lie-origin, se3, log3, log4, quat, dq, linear");
  deform_command->add_option("--weights", deform.weights,
                             "Weight falloff: inverse, cutoff, curve, harmonic (meshes) (inverse touches every probe: "
                             "use cutoff for large rigs)");
  deform_command->add_flag("--arap", deform.arap,
                           "Mesh-based as-rigid-as-possible deformer (meshes; on the CPU): keeps detail and volume");
  deform_command->add_option(
      "--iterations", deform.iterations,
      "--arap: solves per frame (default 1); from the second on, faces away from the probes keep "
      "their rotation and the blend's stretch");
  deform_command->add_option("--stiffness", deform.stiffness,
                             "--arap: face stiffness from this face attribute, or vertex attribute averaged per face "
                             "(an OBJ vertex colour channel: r, g or b)");
  deform_command->add_option("--stiffness-from", deform.stiffness_from,
                             "--arap: learn the face stiffness from example poses of the mesh (faces that stretch "
                             "in them become soft)");
  deform_command->add_option("--constraint-weight", deform.constraint_weight,
                             "--arap: weight of the probes' cut-off constraints against the faces (default 1)");
  deform_command->add_flag("--check", deform.check,
                           "Deform with both backends and report the deviation (exit 1 above 1e-5 of the diagonal)");
  deform_command->add_flag("--velocity-from-motion", deform.velocity_from_motion,
                           "Add the deformer's own motion to the velocity v");
  deform_command->add_option("--vector", deform.vectors,
                             "NAME is a vector, turned and stretched by J: --attribute NAME=vector (v, up, accel and "
                             "force are by default)");
  deform_command->add_option(
      "--attribute", deform.attributes,
      "NAME=TYPE: how attribute NAME follows the deformation: point, vector, normal, quaternion "
      "(x y z w), quaternion-wxyz, matrix (3x3 or 4x4) or none (overrides the rig's attributes)");
  deform_command->add_option("--write-jacobian", deform.write_jacobian,
                             "NAME: write J, the blended linear map at each point, as a new 3x3 matrix attribute "
                             "(PLY NAME_00 .. NAME_22, VDB mat3s)");
  deform_command->add_option(
      "--splats", deform.splats,
      "auto (default): a Gaussian-splat PLY's covariances and spherical harmonics follow J; off: "
      "carried unchanged");
  deform_command->add_option("--position-codec", deform.position_codec,
                             "Codec of P in a .vdb output: null, fxpt16, fxpt8, trnc (default: the input's)");
  deform_command->add_flag("--quiet", deform.quiet,
                           "Print errors only: no notes, warnings, progress or summary (--json still prints)");
  deform_command->add_flag("--stats", deform.stats,
                           "Print read/deform/move/write seconds per frame and the peak memory");
  deform_command->add_flag("--json", deform.json,
                           "Print the run's summary (frames, points, seconds, backend, warnings, check) as one JSON "
                           "object on stdout");
  deform_command->add_option("--chunk", deform.chunk,
                             "I/N: deform only the I-th of N contiguous chunks of --frames, I from 0 to N-1 (a farm "
                             "task, docs/farm.md); I alone with --chunk-size");
  deform_command->add_option("--chunk-size", deform.chunk_size, "K: chunks of K frames, --chunk I picking one")
      ->check(CLI::PositiveNumber);
  deform_command->add_flag("--skip-existing", deform.skip_existing,
                           "Leave alone each output frame already complete: whole on disk, or with --manifest as "
                           "recorded there (same size and checksum)");
  deform_command->add_option("--manifest", deform.manifest,
                             "FILE.json: record each frame as it is written (paths, sizes, checksums, points, "
                             "seconds, backend, machine), for `manifest merge` and `manifest check`");

  std::string info_file;
  bool info_json = false;
  auto* info_command = app.add_subcommand("info", "Describe a point file");
  info_command->add_option("file", info_file, "Point file")->required();
  info_command->add_flag("--json", info_json, "Machine-readable output");

  std::string compare_a, compare_b;
  double tolerance = kDefaultTolerance;
  bool compare_json = false;
  auto* compare_command = app.add_subcommand("compare", "Compare two point files (exit 1 if they differ)");
  compare_command->add_option("a", compare_a, "First file")->required();
  compare_command->add_option("b", compare_b, "Second file")->required();
  compare_command
      ->add_option("--tolerance", tolerance, "Largest allowed difference, relative to A's bounding-box diagonal")
      ->capture_default_str();
  compare_command->add_flag("--json", compare_json, "Machine-readable output");

  ConvertOptions convert;
  auto* convert_command = app.add_subcommand("convert", "Convert a point file between .ply, .xyz and .vdb");
  convert_command->add_option("input", convert.input, "Input points (.ply, .xyz, .vdb)")->required();
  convert_command->add_option("output", convert.output, "Output file; its extension picks the format")->required();
  convert_command
      ->add_option("--voxel-size", convert.voxel_size,
                   ".vdb output: voxel size (default: about 8 points per voxel)")
      ->check(CLI::Number);  // "--voxel-size: ...": the contract's form, which a failed conversion lacks
  convert_command->add_option("--position-codec", convert.position_codec,
                              ".vdb output: how P is stored: null, fxpt16 (default), fxpt8, trnc");
  convert_command->add_flag("--drop-attributes", convert.drop_attributes,
                            "Convert without the attributes the output cannot hold (else an error names them)");

  bool devices_json = false;
  auto* devices_command = app.add_subcommand("devices", "List the Vulkan devices and why any is passed over");
  devices_command->add_flag("--json", devices_json, "Machine-readable output");

  BenchOptions bench;
  auto* bench_command = app.add_subcommand(
      "bench", "Time the deformer end to end on a synthetic cloud, phase by phase, beside the machine's limits");
  bench_command->add_option("--points", bench.points, "Points")->capture_default_str()->check(CLI::NonNegativeNumber);
  bench_command->add_option("--probes", bench.probes, "Probes, placed over the cloud; about 8 reach each point")
      ->capture_default_str();
  bench_command->add_option("--cloud", bench.cloud, "uniform (a box), sphere (a shell) or clustered (Gaussian blobs)")
      ->capture_default_str();
  bench_command->add_option("--blend", bench.blend, "Blend mode")->capture_default_str();
  bench_command->add_option("--weights", bench.weights, "Weight falloff: inverse, cutoff or curve")
      ->capture_default_str();
  bench_command->add_option("--backend", bench.backend, "auto (default), vulkan, simd or cpu")->capture_default_str();
  bench_command->add_option("--device", bench.device, "Vulkan device: index or part of the name");
  bench_command->add_option("--io", bench.io, "Write and read back the deformed cloud: ply, vdb or none")
      ->capture_default_str();
  bench_command->add_option("--repeats", bench.repeats, "Timed runs (the best is reported)")->capture_default_str();
  bench_command->add_flag("--json", bench.json, "Machine-readable output");

  RenderOptions render_options;
  auto* render_command =
      app.add_subcommand("render", "Draw INPUT (deformed by RIG, with its probes) into a PNG picture");
  render_command->add_option("input", render_options.input, "Input points or mesh (.ply, .xyz, .vdb, .obj, .off)")
      ->required();
  render_command->add_option("-o,--output", render_options.output, "Output picture (.png)")->required();
  render_command->add_option("--rig", render_options.rig,
                             "Rig file: deform INPUT before drawing, and draw each probe's axes (red, green, blue) "
                             "thin at its rest frame and thick at its posed frame");
  render_command->add_option("--frame", render_options.frame,
                             "--rig: frame to evaluate the rig at (default 1; fractional allowed)");
  render_command->add_option("--camera", render_options.camera,
                             "FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV: eye, target, up, vertical field of view in degrees "
                             "(default: framed on the drawn geometry and the probes)");
  render_command->add_option("--size", render_options.size,
                             "WxH of the picture, or of each panel, 16 to 8192 (default 640x480)");
  render_command->add_option("--background", render_options.background, "white (default) or dark");
  render_command->add_option("--color", render_options.color,
                             "Colour by: weight:NAME (the weight of probe NAME), displacement (|x' - x|), energy "
                             "(ARAP energy per face, --arap), stiffness, attribute:NAME (any scalar attribute); "
                             "with a colour bar, and the range on stderr");
  render_command->add_option("--compare-blends", render_options.compare_blends,
                             "LIST of blend modes, e.g. lie,quat,linear: one titled panel per mode, side by side, "
                             "with one camera");
  render_command->add_option("--blend", render_options.blend,
                             "--rig: blend mode override: lie, lie-origin, se3, log3, log4, quat, dq, linear");
  render_command->add_option("--weights", render_options.weights,
                             "--rig: weight falloff override: inverse, cutoff, curve, harmonic (meshes)");
  render_command->add_flag("--arap", render_options.arap,
                           "--rig on a mesh: deform with the as-rigid-as-possible solve");
  render_command->add_option("--iterations", render_options.iterations, "--arap: solves per frame (default 1)");
  render_command->add_option(
      "--stiffness", render_options.stiffness,
      "--arap: face stiffness from this face or vertex attribute (also what --color stiffness shows)");
  render_command->add_option("--point-size", render_options.point_size,
                             "Splat radius in pixels (default: a few pixels, smaller for many points)");

  EditOptions edit_options;
  auto* edit_command = app.add_subcommand(
      "edit",
      "Place probes by hand in a browser: serves a page on 127.0.0.1 only (a random token in its URL, which every "
      "request must carry; only its own embedded files; bodies up to 16 MiB) that edits RIG over INPUT's points "
      "with a live preview, and saves to RIG alone");
  edit_command->add_option("rig", edit_options.rig, "Rig file (JSON, docs/rig.md), read and written by save")
      ->required();
  edit_command->add_option("input", edit_options.input, "Input points or mesh (.ply, .xyz, .vdb, .obj, .off)")
      ->required();
  edit_command->add_option("--port", edit_options.port, "Port on 127.0.0.1 (default: any free one)");
  edit_command->add_flag("--open", edit_options.open, "Open the page in the desktop's browser (xdg-open)");

  ManifestOptions manifest_options;
  auto* manifest_command = add_manifest_command(app, manifest_options);
  FarmOptions farm_options;
  auto* farm_command = add_farm_command(app, farm_options);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return report_error(usage_message(app, e, std::vector<std::string>(argv + 1, argv + argc)));
  }

  try {
    if (*deform_command) {
      deform.progress = !deform.quiet && isatty(STDERR_FILENO) != 0;
      std::ostream silent(nullptr);  // discards what it is given
      return checked_stdout(run_deform(deform, deform.quiet ? silent : std::cerr, std::cout));
    }
    if (*render_command) return checked_stdout(run_render(render_options, std::cerr));
    if (*info_command) return checked_stdout(run_info(info_file, info_json, std::cout));
    if (*convert_command) return checked_stdout(run_convert(convert, std::cerr));
    if (*compare_command) return checked_stdout(run_compare(compare_a, compare_b, tolerance, compare_json, std::cout));
    if (*bench_command) return checked_stdout(run_bench(bench, std::cout));
    if (*devices_command) return checked_stdout(run_devices(devices_json, std::cout));
    if (*manifest_command) return checked_stdout(run_manifest(manifest_options, std::cout));
    if (*farm_command) return checked_stdout(run_farm(farm_options, std::cout, std::cerr));
    if (*edit_command) return run_edit(edit_options, std::cerr);
  } catch (const probedeform::EnvironmentError& e) {
    return report_error(e.what(), kEnvironmentFault);
  } catch (const probedeform::Error& e) {
    return report_error(e.what());
  } catch (const std::bad_alloc&) {
    return report_error("out of memory");
  } catch (const std::exception& e) {
    return report_error(running_command(app) + ": internal error: " + foreign_message(e));
  }
  return 0;
}
