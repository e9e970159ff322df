#pragma once
// A frame manifest (docs/farm.md): what a `deform` task wrote, frame by frame — the input
// and output of each frame with their sizes and XXH3-64 checksums, the input's point count
// and attribute names, the seconds, backend, machine and UTC timestamps — and the frames
// that failed, with their exit status and message. One file per task (`deform --manifest`),
// joined by merge_manifests and verified by check_manifest, so that a farm can tell that a
// whole sequence is on disk and is the one that was computed.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace probedeform {

// The sequence every task of a job belongs to: its frames (first to last by step), the
// path patterns (`cache.####.ply`) and, for frames split into parts (`cache.####.part*.vdb`),
// the parts every frame has. Tasks of one job record the same sequence.
struct ManifestSequence {
  int first = 1;
  int last = 1;
  int step = 1;
  std::string input;
  std::string output;
  std::vector<std::string> parts{};  // none: frames are one file each
  bool operator==(const ManifestSequence&) const = default;
};

// A file as it was when recorded.
struct FileRecord {
  std::string path;
  std::uint64_t bytes = 0;
  std::string checksum;  // "xxh3-64:" and 16 hex digits
};

// A record is of one file of a frame: the frame's part (empty for a frame of one file).
struct FrameRecord {
  double frame = 0.0;
  std::string part;
  FileRecord input;
  FileRecord output;
  std::uint64_t points = 0;             // of the input
  std::vector<std::string> attributes;  // of the input, in file order
  double seconds = 0.0;                 // read, deform and write of this frame
  std::string backend;
  std::string machine;
  std::string started;  // UTC, ISO 8601 with milliseconds
  std::string finished;
};

struct FrameFailure {
  double frame = 0.0;
  std::string input;
  int status = 2;  // the exit status the task gave: 2 bad input, 3 the environment, 128 + a signal
  std::string message;
  std::string machine;
  std::string time;    // for a frame cancelled by a signal: when the frame was started
  std::string part{};  // of a split frame
};

struct Manifest {
  std::optional<ManifestSequence> sequence;  // none for a single file
  std::vector<FrameRecord> frames;           // in frame order
  std::vector<FrameFailure> failures;
};

// The file's size and checksum. IoError naming `path` when it cannot be read.
FileRecord record_file(const std::filesystem::path& path);
// The XXH3-64 checksum of `path`, "xxh3-64:0123456789abcdef".
std::string file_checksum(const std::filesystem::path& path);

// Now, or a time point, as "2026-12-24T18:00:00.123Z".
std::string utc_timestamp();
// This machine's host name.
std::string machine_name();

// Reads a manifest; InputError naming `path` when it is not one.
Manifest load_manifest(const std::filesystem::path& path);
// Writes it atomically (util/atomic_file.hpp): a reader sees the old manifest or the new.
void save_manifest(const std::filesystem::path& path, const Manifest& manifest);
// The file's text, as save_manifest writes it.
std::string manifest_text(const Manifest& manifest);

// Records and failures are of a frame's part (the frame itself where it has none), ordered
// by frame, then part in natural order (cli/frame_parts.hpp).
// Adds `record`, replacing any record or failure of the same part.
void add_frame(Manifest& manifest, FrameRecord record);
// Adds `failure`, replacing any failure of the same part (a record of it is left alone).
void add_failure(Manifest& manifest, FrameFailure failure);
// The record of `frame`'s `part`, or null.
const FrameRecord* find_frame(const Manifest& manifest, double frame, const std::string& part = "");

// The manifests of the tasks of one job, joined: for a frame recorded twice, the record
// finished last; a failure only for a frame no task recorded. `names` (the files the
// manifests came from) name the one whose sequence differs from the first's (InputError).
Manifest merge_manifests(const std::vector<Manifest>& manifests, const std::vector<std::string>& names);

// Verifies that every frame of `frames` (by default the manifest's sequence) is recorded,
// every part of it where the sequence has parts, and that each output is on disk with the
// recorded size and checksum and holds the input's point count and attributes (the output
// may add attributes, as --write-jacobian does). Returns nothing when the whole is complete,
// else one line naming the first frame (and part) that is not, with the count of the others.
std::optional<std::string> check_manifest(const Manifest& manifest, const std::optional<std::vector<int>>& frames);

}  // namespace probedeform
