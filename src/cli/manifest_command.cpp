#include "cli/manifest_command.hpp"

#include <algorithm>

#include "cli/manifest.hpp"
#include "pipeline/frame_pattern.hpp"
#include "util/error.hpp"

namespace probedeform {

CLI::App* add_manifest_command(CLI::App& app, ManifestOptions& options) {
  auto* command = app.add_subcommand("manifest", "Merge or check the frame manifests of a farm job (docs/farm.md)");
  command->require_subcommand(1);
  options.merge = command->add_subcommand("merge", "Join the manifests of a job's tasks into OUT");
  options.merge->add_option("out", options.output, "The joined manifest (written atomically)")->required();
  options.merge->add_option("inputs", options.inputs, "The tasks' manifests");
  options.check = command->add_subcommand(
      "check", "Verify that every frame is recorded and on disk as recorded (exit 2 naming the first that is not)");
  options.check->add_option("manifest", options.manifest, "Manifest (merged)")->required();
  options.check->add_option("--frames", options.frames, "Frames A-B[:STEP] that must be whole (default: the job's)");
  return command;
}

int run_manifest(const ManifestOptions& options, std::ostream& out) {
  if (*options.merge) {
    std::vector<Manifest> manifests;
    for (const std::string& input : options.inputs) manifests.push_back(load_manifest(input));
    const Manifest merged = merge_manifests(manifests, options.inputs);
    save_manifest(options.output, merged);
    const bool split = merged.sequence && !merged.sequence->parts.empty();
    out << "probedeform: " << options.output << ": " << merged.frames.size() << (split ? " frame parts" : " frames")
        << " from " << manifests.size() << (manifests.size() == 1 ? " manifest" : " manifests") << '\n';
    return 0;
  }
  const Manifest manifest = load_manifest(options.manifest);
  std::optional<std::vector<int>> frames;
  if (options.frames) frames = parse_frame_range(*options.frames).frames();
  if (!frames && !manifest.sequence && manifest.frames.empty() && manifest.failures.empty()) {
    throw InputError(options.manifest + ": records no frame, and --frames says none to expect");
  }
  if (const std::optional<std::string> problem = check_manifest(manifest, frames)) {
    throw InputError(options.manifest + ": " + *problem);
  }
  std::size_t count = 0, parts = 0;  // frames, and the records of them (one a part)
  std::uint64_t points = 0;
  std::optional<double> last_frame;
  for (const FrameRecord& record : manifest.frames) {
    if (frames && std::find(frames->begin(), frames->end(), record.frame) == frames->end()) continue;
    if (last_frame != record.frame) ++count;
    last_frame = record.frame;
    ++parts;
    points += record.points;
  }
  out << "probedeform: " << options.manifest << ": complete: " << count << (count == 1 ? " frame" : " frames");
  if (parts != count) out << " (" << parts << " parts)";
  out << ", " << points << " points, every output as recorded\n";
  return 0;
}

}  // namespace probedeform
