#include "util/atomic_file.hpp"

#include <fstream>
#include <random>
#include <string>
#include <system_error>

#include "util/error.hpp"

namespace probedeform {

namespace {

std::filesystem::path temporary_sibling(const std::filesystem::path& path) {
  std::random_device device;
  const auto tag = std::to_string(device()) + std::to_string(device());
  auto name = "." + path.filename().string() + ".tmp" + tag;
  return path.parent_path() / name;
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write) {
  const auto temporary = temporary_sibling(path);
  try {
    {
      std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
      if (!stream) throw IoError(path.string() + ": cannot open for writing");
      write(stream);
      stream.flush();
      if (!stream) throw IoError(path.string() + ": write failed");
    }
    std::error_code error;
    std::filesystem::rename(temporary, path, error);
    if (error) throw IoError(path.string() + ": cannot write: " + error.message());
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

}  // namespace probedeform
