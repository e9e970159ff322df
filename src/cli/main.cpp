// probedeform: deform point clouds with probes (Kaji & Liu 2014). The command line of
// shared/spec/cli.md. Exit status: 0 done; 1 a check failed; 2 bad usage or bad input, with
// one line "probedeform: error: <file or option>: <what is wrong>" on stderr.
#include <unistd.h>

#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/bench_command.hpp"
#include "cli/compare_command.hpp"
#include "cli/convert_command.hpp"
#include "cli/deform_command.hpp"
#include "cli/devices_command.hpp"
#include "cli/info_command.hpp"
#include "cli/render_command.hpp"
#include "util/error.hpp"

namespace {

constexpr int kBadInput = 2;

int report_error(const std::string& message) {
  std::cerr << "probedeform: error: " << message << '\n';
  return kBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace probedeform;
  CLI::App app{"probedeform: deform point clouds and meshes with probes (Kaji & Liu 2014)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "probedeform 0.1.0");

  DeformOptions deform;
  auto* deform_command = app.add_subcommand("deform", "Deform INPUT with the probes of RIG, into OUTPUT");
  deform_command->add_option("rig", deform.rig, "Rig file (JSON, shared/spec/rig.md)")->required();
  deform_command->add_option("input", deform.input, "Input points or mesh (.ply, .xyz, .vdb, .obj, .off); #### or $F4 for a sequence")->required();
  deform_command->add_option("-o,--output", deform.output, "Output file (same format as the input)")->required();
  deform_command->add_option("--backend", deform.backend,
                             "vulkan (default; the CPU where no device exists), simd (native float on the CPU's vector "
                             "units) or cpu (the double-precision reference)");
  deform_command->add_option("--device", deform.device, "Vulkan device: index or part of the name (see `devices`)");
  auto* frame_option = deform_command->add_option("--frame", deform.frame, "Frame to evaluate the rig at (default 1; fractional allowed)");
  deform_command->add_option("--frames", deform.frames, "Frame range A-B of a sequence")->excludes(frame_option);
  deform_command->add_option("--blend", deform.blend, "Blend mode: lie, lie-origin, se3, log3, log4, quat, dq, linear");
  deform_command->add_option("--weights", deform.weights,
                             "Weight falloff: inverse, cutoff, curve, harmonic (meshes) (inverse touches every probe: use cutoff for large rigs)");
  deform_command->add_flag("--arap", deform.arap,
                           "Mesh-based as-rigid-as-possible deformer (meshes; on the CPU): keeps detail and volume");
  deform_command->add_option("--iterations", deform.iterations,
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
  deform_command->add_option("--vector", deform.vectors, "Vector attribute prefix transformed by J (default v)");
  deform_command->add_option("--position-codec", deform.position_codec,
                             "Codec of P in a .vdb output: null, fxpt16, fxpt8, trnc (default: the input's)");
  deform_command->add_flag("--stats", deform.stats,
                           "Print read/deform/move/write seconds per frame and the peak memory");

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
  compare_command->add_option("--tolerance", tolerance, "Largest allowed difference, relative to A's bounding-box diagonal")
      ->capture_default_str();
  compare_command->add_flag("--json", compare_json, "Machine-readable output");

  ConvertOptions convert;
  auto* convert_command = app.add_subcommand("convert", "Convert a point file between .ply, .xyz and .vdb");
  convert_command->add_option("input", convert.input, "Input points (.ply, .xyz, .vdb)")->required();
  convert_command->add_option("output", convert.output, "Output file; its extension picks the format")->required();
  convert_command->add_option("--voxel-size", convert.voxel_size,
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
  bench_command->add_option("--points", bench.points, "Points")->capture_default_str();
  bench_command->add_option("--probes", bench.probes, "Probes, placed over the cloud; about 8 reach each point")
      ->capture_default_str();
  bench_command->add_option("--cloud", bench.cloud, "uniform (a box), sphere (a shell) or clustered (Gaussian blobs)")
      ->capture_default_str();
  bench_command->add_option("--blend", bench.blend, "Blend mode")->capture_default_str();
  bench_command->add_option("--weights", bench.weights, "Weight falloff: inverse, cutoff or curve")->capture_default_str();
  bench_command->add_option("--backend", bench.backend, "vulkan, simd or cpu")->capture_default_str();
  bench_command->add_option("--device", bench.device, "Vulkan device: index or part of the name");
  bench_command->add_option("--io", bench.io, "Write and read back the deformed cloud: ply, vdb or none")
      ->capture_default_str();
  bench_command->add_option("--repeats", bench.repeats, "Timed runs (the best is reported)")->capture_default_str();
  bench_command->add_flag("--json", bench.json, "Machine-readable output");

  RenderOptions render_options;
  auto* render_command = app.add_subcommand("render", "Draw INPUT (deformed by RIG, with its probes) into a PNG picture");
  render_command->add_option("input", render_options.input, "Input points or mesh (.ply, .xyz, .vdb, .obj, .off)")->required();
  render_command->add_option("-o,--output", render_options.output, "Output picture (.png)")->required();
  render_command->add_option("--rig", render_options.rig,
                             "Rig file: deform INPUT before drawing, and draw each probe's axes (red, green, blue) "
                             "thin at its rest frame and thick at its posed frame");
  render_command->add_option("--frame", render_options.frame, "--rig: frame to evaluate the rig at (default 1; fractional allowed)");
  render_command->add_option("--camera", render_options.camera,
                             "FX,FY,FZ,AX,AY,AZ,UX,UY,UZ,FOV: eye, target, up, vertical field of view in degrees "
                             "(default: framed on the drawn geometry and the probes)");
  render_command->add_option("--size", render_options.size, "WxH of the picture, or of each panel, 16 to 8192 (default 640x480)");
  render_command->add_option("--background", render_options.background, "white (default) or dark");
  render_command->add_option("--color", render_options.color,
                             "Colour by: weight:NAME (the weight of probe NAME), displacement (|x' - x|), energy "
                             "(ARAP energy per face, --arap), stiffness, attribute:NAME (any scalar attribute); "
                             "with a colour bar, and the range on stderr");
  render_command->add_option("--compare-blends", render_options.compare_blends,
                             "LIST of blend modes, e.g. lie,quat,linear: one titled panel per mode, side by side, "
                             "with one camera");
  render_command->add_option("--blend", render_options.blend, "--rig: blend mode override: lie, lie-origin, se3, log3, log4, quat, dq, linear");
  render_command->add_option("--weights", render_options.weights, "--rig: weight falloff override: inverse, cutoff, curve, harmonic (meshes)");
  render_command->add_flag("--arap", render_options.arap, "--rig on a mesh: deform with the as-rigid-as-possible solve");
  render_command->add_option("--iterations", render_options.iterations, "--arap: solves per frame (default 1)");
  render_command->add_option("--stiffness", render_options.stiffness,
                             "--arap: face stiffness from this face or vertex attribute (also what --color stiffness shows)");
  render_command->add_option("--point-size", render_options.point_size,
                             "Splat radius in pixels (default: a few pixels, smaller for many points)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return report_error(e.what());
  }

  try {
    if (*deform_command) {
      deform.progress = isatty(STDERR_FILENO) != 0;
      return run_deform(deform, std::cerr);
    }
    if (*render_command) return run_render(render_options, std::cerr);
    if (*info_command) return run_info(info_file, info_json, std::cout);
    if (*convert_command) return run_convert(convert, std::cerr);
    if (*compare_command) return run_compare(compare_a, compare_b, tolerance, compare_json, std::cout);
    if (*bench_command) return run_bench(bench, std::cout);
    if (*devices_command) return run_devices(devices_json, std::cout);
  } catch (const probedeform::Error& e) {
    return report_error(e.what());
  } catch (const std::bad_alloc&) {
    return report_error("out of memory");
  } catch (const std::exception& e) {
    return report_error(std::string("internal error: ") + e.what());
  }
  return 0;
}
