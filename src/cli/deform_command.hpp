#pragma once
// `probedeform deform RIG INPUT -o OUTPUT ...` (docs/cli.md).
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace probedeform {

struct DeformOptions {
  std::string rig;
  std::string input;
  std::string output;
  std::optional<std::string> backend;  // auto (as none), vulkan, simd or cpu
  std::optional<std::string> device;   // --device NAME|INDEX of the Vulkan backend
  std::optional<double> frame;         // default 1
  std::optional<std::string> frames;   // "A-B" or "A-B:STEP"
  std::optional<std::string> blend;    // overrides the rig's blend
  std::optional<std::string> weights;  // overrides the rig's falloff (every component)
  bool arap = false;
  std::optional<int> iterations;
  std::optional<std::string> stiffness;     // --arap: face or vertex attribute giving α
  std::vector<std::string> stiffness_from;  // --arap: example meshes α is learnt from
  std::optional<double> constraint_weight;  // --arap: κ (default 1)
  bool check = false;
  bool velocity_from_motion = false;
  std::vector<std::string> vectors;           // --vector NAME: NAME is a vector (v is by default)
  std::vector<std::string> attributes;        // --attribute NAME=TYPE
  std::optional<std::string> splats;          // --splats auto (default) or off
  std::optional<std::string> write_jacobian;  // --write-jacobian NAME: J per point, a new 3x3 attribute
  bool progress = false;                      // stderr is a terminal: one bar for the whole run
  std::optional<std::string> position_codec;  // .vdb output: null, fxpt16, fxpt8, trnc
  bool stats = false;                         // per-frame read/deform/move/write times, peak memory
  bool quiet = false;                         // errors only: the log is not written
  bool json = false;                          // the summary as one JSON object on `out`, not a line on the log
  // A farm task (docs/farm.md): which chunk of --frames, frames already complete left
  // alone, and the manifest of what it wrote.
  std::optional<std::string> chunk;       // "I/N", I from 0; or "I" with chunk_size
  std::optional<std::size_t> chunk_size;  // --chunk-size K
  bool skip_existing = false;
  std::optional<std::string> manifest;  // --manifest FILE.json
};

// The largest deviation --check allows, relative to the input's bounding-box diagonal.
inline constexpr double kCheckTolerance = 1e-5;

// Runs the command; returns the exit status (1: --check found a deviation above
// kCheckTolerance). Notes, warnings, progress and the summary go to `log`; with --json the
// summary goes to `out` instead. Throws probedeform::Error for bad input.
int run_deform(const DeformOptions& options, std::ostream& log, std::ostream& out);

}  // namespace probedeform
