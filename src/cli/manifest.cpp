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
  return {{"frame", record.frame},
          {"input", input},
          {"output", to_json(record.output)},
          {"seconds", record.seconds},
          {"backend", record.backend},
          {"machine", record.machine},
          {"started", record.started},
          {"finished", record.finished}};
}

json to_json(const FrameFailure& failure) {
  return {{"frame", failure.frame},     {"input", failure.input},     {"status", failure.status},
          {"message", failure.message}, {"machine", failure.machine}, {"time", failure.time}};
}

FileRecord file_from_json(const json& j) {
  return {j.at("path").get<std::string>(), j.at("bytes").get<std::uint64_t>(), j.at("checksum").get<std::string>()};
}

FrameRecord frame_from_json(const json& j) {
  FrameRecord record;
  record.frame = j.at("frame").get<double>();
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
          j.at("message").get<std::string>(), j.at("machine").get<std::string>(), j.at("time").get<std::string>()};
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
      manifest.sequence = ManifestSequence{s.at("first").get<int>(), s.at("last").get<int>(), s.at("step").get<int>(),
                                           s.at("input").get<std::string>(), s.at("output").get<std::string>()};
    }
    for (const json& f : j.at("frames")) manifest.frames.push_back(frame_from_json(f));
    for (const json& f : j.at("failures")) manifest.failures.push_back(failure_from_json(f));
    return manifest;
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": not a probedeform manifest: " + e.what());
  }
}

void save_manifest(const std::filesystem::path& path, const Manifest& manifest) {
  json j = {{"probedeform_manifest", kManifestVersion}};
  if (manifest.sequence) {
    const ManifestSequence& s = *manifest.sequence;
    j["sequence"] = {{"first", s.first}, {"last", s.last}, {"step", s.step}, {"input", s.input}, {"output", s.output}};
  }
  j["frames"] = json::array();
  for (const FrameRecord& record : manifest.frames) j["frames"].push_back(to_json(record));
  j["failures"] = json::array();
  for (const FrameFailure& failure : manifest.failures) j["failures"].push_back(to_json(failure));
  write_file_atomically(path, [&](std::ostream& out) { out << j.dump(1) << '\n'; });
}

void add_frame(Manifest& manifest, FrameRecord record) {
  const double frame = record.frame;
  std::erase_if(manifest.failures, [&](const FrameFailure& f) { return f.frame == frame; });
  std::erase_if(manifest.frames, [&](const FrameRecord& r) { return r.frame == frame; });
  const auto at = std::upper_bound(manifest.frames.begin(), manifest.frames.end(), frame,
                                   [](double f, const FrameRecord& r) { return f < r.frame; });
  manifest.frames.insert(at, std::move(record));
}

void add_failure(Manifest& manifest, FrameFailure failure) {
  const double frame = failure.frame;
  std::erase_if(manifest.failures, [&](const FrameFailure& f) { return f.frame == frame; });
  const auto at = std::upper_bound(manifest.failures.begin(), manifest.failures.end(), frame,
                                   [](double f, const FrameFailure& r) { return f < r.frame; });
  manifest.failures.insert(at, std::move(failure));
}

const FrameRecord* find_frame(const Manifest& manifest, double frame) {
  for (const FrameRecord& record : manifest.frames) {
    if (record.frame == frame) return &record;
  }
  return nullptr;
}

Manifest merge_manifests(const std::vector<Manifest>& manifests, const std::vector<std::string>& names) {
  Manifest merged;
  if (manifests.empty()) return merged;
  merged.sequence = manifests.front().sequence;
  for (std::size_t i = 0; i < manifests.size(); ++i) {
    if (manifests[i].sequence != merged.sequence) {
      throw InputError(names.at(i) + ": records another sequence than " + names.front() +
                       " (the manifests of different jobs)");
    }
    for (const FrameRecord& record : manifests[i].frames) {
      const FrameRecord* earlier = find_frame(merged, record.frame);
      // ISO 8601 timestamps of one length order as text.
      if (!earlier || earlier->finished < record.finished) add_frame(merged, record);
    }
  }
  for (const Manifest& manifest : manifests) {
    for (const FrameFailure& failure : manifest.failures) {
      if (!find_frame(merged, failure.frame)) add_failure(merged, failure);
    }
  }
  return merged;
}

std::optional<std::string> check_manifest(const Manifest& manifest, const std::optional<std::vector<int>>& frames) {
  std::vector<double> wanted;
  if (frames) {
    wanted.assign(frames->begin(), frames->end());
  } else if (manifest.sequence) {
    const ManifestSequence& s = *manifest.sequence;
    for (int f : FrameRange{s.first, s.last, s.step}.frames()) wanted.push_back(f);
  } else {
    for (const FrameRecord& record : manifest.frames) wanted.push_back(record.frame);
    for (const FrameFailure& failure : manifest.failures) wanted.push_back(failure.frame);
  }
  std::optional<std::string> first;
  std::size_t others = 0;
  for (const double frame : wanted) {
    std::optional<std::string> problem;
    if (const FrameRecord* record = find_frame(manifest, frame)) {
      problem = frame_problem(*record);
    } else {
      const auto failure = std::find_if(manifest.failures.begin(), manifest.failures.end(),
                                        [&](const FrameFailure& f) { return f.frame == frame; });
      problem = failure == manifest.failures.end() ? std::string("not recorded: no task wrote it")
                                                   : "failed on " + failure->machine + " (exit " +
                                                         std::to_string(failure->status) + "): " + failure->message;
    }
    if (!problem) continue;
    if (first) {
      ++others;
    } else {
      first = "frame " + frame_text(frame) + ": " + *problem;
    }
  }
  if (first && others > 0) {
    *first += "; " + std::to_string(others) + (others == 1 ? " other frame" : " other frames") + " incomplete too";
  }
  return first;
}

}  // namespace probedeform
