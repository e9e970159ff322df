#include "cli/frame_parts.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>
#include <system_error>

#include "util/error.hpp"

namespace probedeform {

namespace fs = std::filesystem;

namespace {

bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

std::string frame_text(double frame) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", frame);
  return text;
}

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (is_digit(a[i]) && is_digit(b[j])) {
      std::size_t ei = i, ej = j;
      while (ei < a.size() && is_digit(a[ei])) ++ei;
      while (ej < b.size() && is_digit(b[ej])) ++ej;
      // Leading zeros aside, the longer run is the larger number.
      std::size_t zi = i, zj = j;
      while (zi + 1 < ei && a[zi] == '0') ++zi;
      while (zj + 1 < ej && b[zj] == '0') ++zj;
      if (ei - zi != ej - zj) return ei - zi < ej - zj;
      const int order = a.compare(zi, ei - zi, b, zj, ej - zj);
      if (order != 0) return order < 0;
      if (ei - i != ej - j) return ei - i < ej - j;  // "01" after "1": an order for every pair
      i = ei;
      j = ej;
      continue;
    }
    if (a[i] != b[j]) return a[i] < b[j];
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}

std::vector<std::string> frame_parts(const FramePattern& input, double frame) {
  const fs::path glob(input.path_for(frame));
  const std::string name = glob.filename().string();
  const std::size_t star = name.find('*');
  const std::string prefix = name.substr(0, star), suffix = name.substr(star + 1);
  const fs::path folder = glob.has_parent_path() ? glob.parent_path() : fs::path(".");
  std::vector<std::string> parts;
  std::error_code error;
  for (fs::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
    const std::string entry = it->path().filename().string();
    if (entry.size() <= prefix.size() + suffix.size() || !entry.starts_with(prefix) || !entry.ends_with(suffix)) {
      continue;
    }
    std::error_code type_error;
    if (!fs::is_regular_file(it->path(), type_error)) continue;  // a folder that happens to match
    parts.push_back(entry.substr(prefix.size(), entry.size() - prefix.size() - suffix.size()));
  }
  std::sort(parts.begin(), parts.end(), natural_less);
  return parts;
}

std::vector<std::string> common_parts(const FramePattern& input, const std::vector<double>& frames) {
  std::vector<std::string> first;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::vector<std::string> parts = frame_parts(input, frames[i]);
    if (parts.empty()) {
      throw IoError(input.path_for(frames[i]) + ": cannot open: no file matches (frame " + frame_text(frames[i]) + ")");
    }
    if (i == 0) {
      first = parts;
      continue;
    }
    if (parts == first) continue;
    const std::set<std::string> have(parts.begin(), parts.end()), had(first.begin(), first.end());
    const auto lacking =
        std::find_if(first.begin(), first.end(), [&](const std::string& p) { return !have.contains(p); });
    const std::string rule = " (every frame of a job must have the same parts)";
    if (lacking != first.end()) {
      throw InputError(input.pattern() + ": frame " + frame_text(frames[i]) + " has no part '" + *lacking + "' (no " +
                       input.path_for(frames[i], *lacking) + "), which frame " + frame_text(frames[0]) + " has" + rule);
    }
    const auto extra = std::find_if(parts.begin(), parts.end(), [&](const std::string& p) { return !had.contains(p); });
    throw InputError(input.pattern() + ": frame " + frame_text(frames[i]) + " has a part '" + *extra + "' (" +
                     input.path_for(frames[i], *extra) + ") that frame " + frame_text(frames[0]) + " has not" + rule);
  }
  return first;
}

}  // namespace probedeform
