#include "cli/manifest.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

// Header-only use of Debian's libxxhash-dev: nothing to link.
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "cli/frame_parts.hpp"
#include "pipeline/frame_pattern.hpp"
#include "pipeline/point_files.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

using nlohmann::json;

constexpr int kManifestVersion = 1;
constexpr const char* kChecksumPrefix = "xxh3-64:";
// Read in pieces this large: enough to keep XXH3 (tens of GB/s) fed from the page cache.
constexpr std::size_t kReadBytes = 1 << 20;

std::string frame_text(double frame) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", frame);
  return text;
}

json to_json(const FileRecord& file) {
  return {{"path", file.path}, {"bytes", file.bytes}, {"checksum", file.checksum}};
}

json to_json(const FrameRecord& record) {
  json input = to_json(record.input);
  input["points"] = record.points;
  input["attributes"] = record.attributes;
  json j = {{"frame", record.frame},
            {"input", input},
            {"output", to_json(record.output)},
            {"seconds", record.seconds},
            {"backend", record.backend},
            {"machine", record.machine},
            {"started", record.started},
            {"finished", record.finished}};
  if (!record.part.empty()) j["part"] = record.part;
  return j;
}

json to_json(const FrameFailure& failure) {
  json j = {{"frame", failure.frame},     {"input", failure.input},     {"status", failure.status},
            {"message", failure.message}, {"machine", failure.machine}, {"time", failure.time}};
  if (!failure.part.empty()) j["part"] = failure.part;
  return j;
}

// Records and failures in frame order, a frame's parts in natural order.
template <typename A, typename B>
bool unit_less(const A& a, const B& b) {
  return a.frame != b.frame ? a.frame < b.frame : natural_less(a.part, b.part);
}

template <typename T>
void insert_in_order(std::vector<T>& list, T item) {
  std::erase_if(list, [&](const T& other) { return other.frame == item.frame && other.part == item.part; });
  const auto at = std::upper_bound(list.begin(), list.end(), item, unit_less<T, T>);
  list.insert(at, std::move(item));
}

// "frame 7", or "frame 7 part 2" for a part of a split frame.
std::string unit_text(double frame, const std::string& part) {
  return "frame " + frame_text(frame) + (part.empty() ? "" : " part " + part);
}

FileRecord file_from_json(const json& j) {
  return {j.at("path").get<std::string>(), j.at("bytes").get<std::uint64_t>(), j.at("checksum").get<std::string>()};
}

FrameRecord frame_from_json(const json& j) {
  FrameRecord record;
  record.frame = j.at("frame").get<double>();
  record.part = j.value("part", std::string());
  record.input = file_from_json(j.at("input"));
  record.points = j.at("input").at("points").get<std::uint64_t>();
  record.attributes = j.at("input").at("attributes").get<std::vector<std::string>>();
  record.output = file_from_json(j.at("output"));
  record.seconds = j.at("seconds").get<double>();
  record.backend = j.at("backend").get<std::string>();
  record.machine = j.at("machine").get<std::string>();
  record.started = j.at("started").get<std::string>();
  record.finished = j.at("finished").get<std::string>();
  return record;
}

FrameFailure failure_from_json(const json& j) {
  return {j.at("frame").get<double>(),        j.at("input").get<std::string>(),   j.at("status").get<int>(),
          j.at("message").get<std::string>(), j.at("machine").get<std::string>(), j.at("time").get<std::string>(),
          j.value("part", std::string())};
}

// What is wrong with one recorded frame on disk, or nothing.
std::optional<std::string> frame_problem(const FrameRecord& record) {
  const std::string& path = record.output.path;
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  if (error) return path + ": missing (" + error.message() + ")";
  if (bytes != record.output.bytes) {
    return path + ": " + std::to_string(bytes) + " bytes, the manifest says " + std::to_string(record.output.bytes);
  }
  if (file_checksum(path) != record.output.checksum) return path + ": its checksum is not the manifest's";
  std::unique_ptr<io::PointFile> file;
  try {
    file = open_point_file_compressed(path);
  } catch (const Error& e) {
    return std::string(e.what());
  }
  if (file->point_count() != record.points) {
    return path + ": " + std::to_string(file->point_count()) + " points, its input " + record.input.path + " had " +
           std::to_string(record.points);
  }
  std::set<std::string> names;
  for (const io::AttributeInfo& a : file->attributes()) names.insert(a.name);
  for (const std::string& name : record.attributes) {
    if (!names.contains(name)) return path + ": lacks attribute '" + name + "' of its input " + record.input.path;
  }
  return std::nullopt;
}

}  // namespace

std::string file_checksum(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError(path.string() + ": cannot open: " + std::strerror(errno));
  XXH3_state_t state;
  XXH3_64bits_reset(&state);
  std::vector<char> buffer(kReadBytes);
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      throw IoError(path.string() + ": cannot read: " + std::strerror(saved));
    }
    XXH3_64bits_update(&state, buffer.data(), static_cast<std::size_t>(n));
  }
  ::close(fd);
  char text[32];
  std::snprintf(text, sizeof text, "%s%016llx", kChecksumPrefix,
                static_cast<unsigned long long>(XXH3_64bits_digest(&state)));
  return text;
}

FileRecord record_file(const std::filesystem::path& path) {
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  if (error) throw IoError(path.string() + ": cannot read: " + error.message());
  return {path.string(), bytes, file_checksum(path)};
}

std::string utc_timestamp() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto millis = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[40];
  const std::size_t length = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(text + length, sizeof text - length, ".%03dZ", static_cast<int>(millis));
  return text;
}

std::string machine_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

Manifest load_manifest(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open: " + std::strerror(errno));
  try {
    const json j = json::parse(in);
    if (!j.is_object() || j.value("probedeform_manifest", 0) != kManifestVersion) {
      throw InputError(path.string() + ": not a probedeform manifest (version " + std::to_string(kManifestVersion) +
                       ")");
    }
    Manifest manifest;
    if (j.contains("sequence")) {
      const json& s = j.at("sequence");
      manifest.sequence =
          ManifestSequence{s.at("first").get<int>(),          s.at("last").get<int>(),
                           s.at("step").get<int>(),           s.at("input").get<std::string>(),
                           s.at("output").get<std::string>(), s.value("parts", std::vector<std::string>())};
    }
    for (const json& f : j.at("frames")) manifest.frames.push_back(frame_from_json(f));
    for (const json& f : j.at("failures")) manifest.failures.push_back(failure_from_json(f));
    return manifest;
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": not a probedeform manifest: " + e.what());
  }
}

void save_manifest(const std::filesystem::path& path, const Manifest& manifest) {
  const std::string text = manifest_text(manifest);
  write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

std::string manifest_text(const Manifest& manifest) {
  json j = {{"probedeform_manifest", kManifestVersion}};
  if (manifest.sequence) {
    const ManifestSequence& s = *manifest.sequence;
    j["sequence"] = {{"first", s.first}, {"last", s.last}, {"step", s.step}, {"input", s.input}, {"output", s.output}};
    if (!s.parts.empty()) j["sequence"]["parts"] = s.parts;
  }
  j["frames"] = json::array();
  for (const FrameRecord& record : manifest.frames) j["frames"].push_back(to_json(record));
  j["failures"] = json::array();
  for (const FrameFailure& failure : manifest.failures) j["failures"].push_back(to_json(failure));
  return j.dump(1) + '\n';
}

void add_frame(Manifest& manifest, FrameRecord record) {
  std::erase_if(manifest.failures,
                [&](const FrameFailure& f) { return f.frame == record.frame && f.part == record.part; });
  insert_in_order(manifest.frames, std::move(record));
}

void add_failure(Manifest& manifest, FrameFailure failure) { insert_in_order(manifest.failures, std::move(failure)); }

const FrameRecord* find_frame(const Manifest& manifest, double frame, const std::string& part) {
  for (const FrameRecord& record : manifest.frames) {
    if (record.frame == frame && record.part == part) return &record;
  }
  return nullptr;
}

Manifest merge_manifests(const std::vector<Manifest>& manifests, const std::vector<std::string>& names) {
  Manifest merged;
  if (manifests.empty()) return merged;
  merged.sequence = manifests.front().sequence;
  for (std::size_t i = 0; i < manifests.size(); ++i) {
    const auto& sequence = manifests[i].sequence;
    if (sequence != merged.sequence) {
      if (sequence && merged.sequence && sequence->parts != merged.sequence->parts) {
        throw InputError(names.at(i) + ": records other parts of the frames than " + names.front() + " (" +
                         std::to_string(sequence->parts.size()) + " against " +
                         std::to_string(merged.sequence->parts.size()) +
                         "): the input's parts changed between its tasks");
      }
      throw InputError(names.at(i) + ": records another sequence than " + names.front() +
                       " (the manifests of different jobs)");
    }
    for (const FrameRecord& record : manifests[i].frames) {
      const FrameRecord* earlier = find_frame(merged, record.frame, record.part);
      // ISO 8601 timestamps of one length order as text.
      if (!earlier || earlier->finished < record.finished) add_frame(merged, record);
    }
  }
  for (const Manifest& manifest : manifests) {
    for (const FrameFailure& failure : manifest.failures) {
      if (!find_frame(merged, failure.frame, failure.part)) add_failure(merged, failure);
    }
  }
  return merged;
}

std::optional<std::string> check_manifest(const Manifest& manifest, const std::optional<std::vector<int>>& frames) {
  struct Unit {
    double frame;
    std::string part;
  };
  std::vector<Unit> wanted;
  std::vector<double> wanted_frames;
  if (frames) {
    wanted_frames.assign(frames->begin(), frames->end());
  } else if (manifest.sequence) {
    const ManifestSequence& s = *manifest.sequence;
    for (int f : FrameRange{s.first, s.last, s.step}.frames()) wanted_frames.push_back(f);
  }
  if (manifest.sequence || frames) {
    // A split frame is whole when every part the job's sequence names is (without a
    // sequence, the parts recorded of it).
    for (const double frame : wanted_frames) {
      std::vector<std::string> parts;
      if (manifest.sequence) parts = manifest.sequence->parts;
      if (!manifest.sequence) {
        for (const FrameRecord& r : manifest.frames) {
          if (r.frame == frame) parts.push_back(r.part);
        }
        for (const FrameFailure& f : manifest.failures) {
          if (f.frame == frame && !find_frame(manifest, f.frame, f.part)) parts.push_back(f.part);
        }
      }
      if (parts.empty()) parts.emplace_back();
      for (std::string& part : parts) wanted.push_back({frame, std::move(part)});
    }
  } else {
    for (const FrameRecord& record : manifest.frames) wanted.push_back({record.frame, record.part});
    for (const FrameFailure& failure : manifest.failures) wanted.push_back({failure.frame, failure.part});
  }
  const bool split = std::any_of(wanted.begin(), wanted.end(), [](const Unit& u) { return !u.part.empty(); });
  std::optional<std::string> first;
  std::size_t others = 0;
  for (const Unit& unit : wanted) {
    std::optional<std::string> problem;
    if (const FrameRecord* record = find_frame(manifest, unit.frame, unit.part)) {
      problem = frame_problem(*record);
    } else {
      const auto failure = std::find_if(manifest.failures.begin(), manifest.failures.end(), [&](const FrameFailure& f) {
        return f.frame == unit.frame && f.part == unit.part;
      });
      if (failure == manifest.failures.end()) {
        problem = "not recorded: no task wrote it";
      } else {
        // 128 + a signal: the task was stopped (scancel, a time limit) while at this frame.
        problem = std::string(failure->status > 128 ? "cancelled on " : "failed on ") + failure->machine + " (exit " +
                  std::to_string(failure->status) + "): " + failure->message;
      }
    }
    if (!problem) continue;
    if (first) {
      ++others;
    } else {
      first = unit_text(unit.frame, unit.part) + ": " + *problem;
    }
  }
  if (first && others > 0) {
    const char* what =
        split ? (others == 1 ? " other part" : " other parts") : (others == 1 ? " other frame" : " other frames");
    *first += "; " + std::to_string(others) + what + " incomplete too";
  }
  return first;
}

}  // namespace probedeform
