#pragma once
// `probedeform farm slurm RIG INPUT -o OUTPUT --frames A-B[:STEP] --tasks N [--partition P]
// [--cpus C] [--mem M] [--dir DIR] [--submit]` (docs/farm.md): writes a Slurm job array of N
// tasks, each deforming its chunk of the frames (`deform --chunk $SLURM_ARRAY_TASK_ID/N
// --skip-existing --manifest ...`), and a job that runs after all of them, however they
// ended, to merge their manifests and check the whole sequence. --submit submits both with
// sbatch and prints their job ids.
#include <optional>
#include <ostream>
#include <string>

#include <CLI/CLI.hpp>

namespace probedeform {

struct FarmOptions {
  std::string rig;
  std::string input;
  std::string output;
  std::string frames;  // A-B[:STEP]
  std::size_t tasks = 1;
  std::optional<std::string> partition;
  std::optional<std::size_t> cpus;
  std::optional<std::string> mem;      // sbatch --mem: 4G, 2000M
  std::optional<std::string> time;     // sbatch --time of each task
  std::optional<std::string> backend;  // deform --backend
  std::optional<std::string> dir;      // the scripts, logs and manifests (default: OUTPUT's folder/farm)
  std::string executable;              // probedeform as the tasks run it (default: this one)
  bool submit = false;
};

// Adds `farm` with its `slurm` subcommand to `app`, their values into `options`.
CLI::App* add_farm_command(CLI::App& app, FarmOptions& options);

int run_farm(const FarmOptions& options, std::ostream& out, std::ostream& log);

}  // namespace probedeform
