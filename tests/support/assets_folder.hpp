#pragma once
// Where a test finds the bundled assets (assets/ of the source tree): PROBEDEFORM_ASSETS
// from the environment where it is set, else an `assets` folder beside the test executable
// (a copied bundle), else the source tree's, compiled in. So a test executable copied
// elsewhere runs with nothing but its folder or the variable.
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace probedeform::testing {

inline std::filesystem::path assets_folder() {
  if (const char* set = std::getenv("PROBEDEFORM_ASSETS"); set != nullptr && *set != '\0') {
    return std::filesystem::path(set);
  }
  std::error_code error;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::filesystem::path beside = executable.parent_path() / "assets";
    if (std::filesystem::is_directory(beside / "rigs", error)) return beside;
  }
  return std::filesystem::path(PROBEDEFORM_ASSETS);
}

}  // namespace probedeform::testing
