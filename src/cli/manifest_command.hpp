#pragma once
// `probedeform manifest merge OUT.json IN.json...` joins the manifests of a job's tasks;
// `probedeform manifest check MANIFEST.json [--frames A-B[:STEP]]` verifies that the whole
// sequence is on disk as recorded (cli/manifest.hpp, docs/farm.md). An incomplete or
// inconsistent sequence is an InputError (exit 2) naming the first frame that is not whole.
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace probedeform {

struct ManifestOptions {
  CLI::App* merge = nullptr;
  CLI::App* check = nullptr;
  std::string output;               // merge: the joined manifest
  std::vector<std::string> inputs;  // merge: the tasks' manifests (none: an empty one)
  std::string manifest;             // check
  std::optional<std::string> frames;
};

// Adds `manifest` with its two subcommands to `app`, their values into `options`.
CLI::App* add_manifest_command(CLI::App& app, ManifestOptions& options);

int run_manifest(const ManifestOptions& options, std::ostream& out);

}  // namespace probedeform
