#pragma once
// `probedeform deform RIG INPUT -o OUTPUT ...` (shared/spec/cli.md).
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace probedeform {

struct DeformOptions {
  std::string rig;
  std::string input;
  std::string output;
  std::optional<std::string> backend;  // vulkan, simd or cpu; none: vulkan, else the CPU with a note
  std::optional<std::string> device;   // --device NAME|INDEX of the Vulkan backend
  std::optional<double> frame;         // default 1
  std::optional<std::string> frames;   // "A-B"
  std::optional<std::string> blend;    // overrides the rig's blend
  std::optional<std::string> weights;  // overrides the rig's falloff (every component)
  bool arap = false;
  std::optional<int> iterations;
  std::optional<std::string> stiffness;           // --arap: face or vertex attribute giving α
  std::vector<std::string> stiffness_from;        // --arap: example meshes α is learnt from
  std::optional<double> constraint_weight;        // --arap: κ (default 1)
  bool check = false;
  bool velocity_from_motion = false;
  std::vector<std::string> vectors = {"v"};  // prefixes of vector attributes
  bool progress = false;               // stderr is a terminal
  std::optional<std::string> position_codec;  // .vdb output: null, fxpt16, fxpt8, trnc
  bool stats = false;                  // per-frame read/deform/move/write times, peak memory
};

// The largest deviation --check allows, relative to the input's bounding-box diagonal.
inline constexpr double kCheckTolerance = 1e-5;

// Runs the command; returns the exit status (1: --check found a deviation above
// kCheckTolerance). Throws probedeform::Error for bad input.
int run_deform(const DeformOptions& options, std::ostream& log);

}  // namespace probedeform
