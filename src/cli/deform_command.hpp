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
  std::string backend = "cpu";         // cpu until the Vulkan backend lands
  std::optional<double> frame;         // default 1
  std::optional<std::string> frames;   // "A-B"
  std::optional<std::string> blend;    // overrides the rig's blend
  std::optional<std::string> weights;  // overrides the rig's falloff (every component)
  bool arap = false;
  std::optional<int> iterations;
  bool check = false;
  bool velocity_from_motion = false;
  std::vector<std::string> vectors = {"v"};  // prefixes of vector attributes
  bool progress = false;               // stderr is a terminal
};

// Runs the command; returns the exit status. Throws probedeform::Error for bad input.
int run_deform(const DeformOptions& options, std::ostream& log);

}  // namespace probedeform
