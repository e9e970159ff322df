#include "cli/farm_task.hpp"

#include <cstdio>

#include "cli/frame_chunk.hpp"
#include "pipeline/frame_pattern.hpp"
#include "pipeline/one_line.hpp"

namespace probedeform {

namespace {

// The job's sequence as the manifest records it (none for a single file), with the parts
// every frame has (plan_frames saw to it that they are the same).
std::optional<ManifestSequence> sequence_of(const DeformOptions& options, const std::vector<FrameJob>& all) {
  if (!options.frames) return std::nullopt;
  const FrameRange range = parse_frame_range(*options.frames);
  ManifestSequence sequence{range.first, range.last, range.step, options.input, options.output, {}};
  for (const FrameJob& job : all) {
    if (job.frame != all.front().frame) break;
    if (!job.part.empty()) sequence.parts.push_back(job.part);
  }
  return sequence;
}

// Without a manifest, an output is complete when its header reads and its length is the
// header's (a text format: a regular file).
bool output_whole(const FrameJob& job) {
  try {
    check_frame_headers({FrameJob{job.frame, job.output, job.output, job.part}});
    return true;
  } catch (const Error&) {
    return false;
  }
}

// "1-12, 19, 21-24": frames as runs of consecutive jobs.
std::string frame_runs(const std::vector<double>& frames) {
  std::string text;
  char piece[64];
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (j == i) {
      std::snprintf(piece, sizeof piece, "%g", frames[i]);
    } else {
      std::snprintf(piece, sizeof piece, "%g-%g", frames[i], frames[j]);
    }
    text += (text.empty() ? "" : ", ") + std::string(piece);
    i = j + 1;
  }
  return text;
}

// The jobs left alone: runs of frames, and for a split frame of which only some parts were
// left alone, "3 (parts 0, 2)".
std::string skipped_text(const std::vector<FrameJob>& skipped) {
  if (skipped.front().part.empty()) {
    std::vector<double> frames;
    for (const FrameJob& job : skipped) frames.push_back(job.frame);
    return frame_runs(frames);
  }
  std::string text;
  for (std::size_t i = 0; i < skipped.size();) {
    std::size_t j = i;
    std::string parts = skipped[i].part;
    while (j + 1 < skipped.size() && skipped[j + 1].frame == skipped[i].frame) parts += ", " + skipped[++j].part;
    char frame[32];
    std::snprintf(frame, sizeof frame, "%g", skipped[i].frame);
    text += (text.empty() ? "" : "; ") + std::string(frame) + (j == i ? " (part " : " (parts ") + parts + ")";
    i = j + 1;
  }
  return text;
}

}  // namespace

FarmTask::FarmTask(const DeformOptions& options, const std::vector<FrameJob>& all, std::ostream& log) {
  std::size_t begin = 0, end = all.size();
  if (options.chunk) {
    const ChunkBounds bounds = chunk_bounds(all.size(), parse_chunk_option(*options.chunk), options.chunk_size);
    begin = bounds.begin;
    end = bounds.end;
  } else if (options.chunk_size) {
    throw InputError("--chunk-size: says how long a chunk is; --chunk I says which one to deform");
  }
  if (options.manifest) manifest_.emplace(*options.manifest, sequence_of(options, all));
  std::vector<FrameJob> skipped;
  for (std::size_t i = begin; i < end; ++i) {
    const FrameJob& job = all[i];
    const bool complete =
        options.skip_existing &&
        (manifest_ ? manifest_->complete_record(job.frame, job.output, job.part) != nullptr : output_whole(job));
    if (complete) {
      skipped.push_back(job);
    } else {
      jobs_.push_back(job);
    }
  }
  if (begin == end && options.chunk) {
    log << "probedeform: note: --chunk " << *options.chunk << ": no frames in this chunk (" << all.size()
        << " frames in all)\n";
  }
  if (!skipped.empty()) {
    const bool split = !skipped.front().part.empty();
    log << "probedeform: note: --skip-existing: " << skipped.size() << " of " << end - begin
        << (split ? " frame parts" : " frames") << " already complete, left alone: " << skipped_text(skipped) << '\n';
  }
  if (manifest_) manifest_->save();
}

void FarmTask::check_headers() {
  for (const FrameJob& job : jobs_) {
    try {
      check_frame_headers({job});
    } catch (const Error& error) {
      frame_failed(job, error);
      throw;
    }
  }
}

void FarmTask::frame_started(const FrameJob& job) {
  if (!manifest_) return;
  started_[{job.frame, job.part}] = utc_timestamp();
  manifest_->started(job.frame, job.part, job.input);
}

void FarmTask::frame_written(const FrameJob& job, std::uint64_t points, std::vector<std::string> attributes,
                             double seconds, const std::string& backend) {
  if (!manifest_) return;
  const auto started = started_.find({job.frame, job.part});
  FrameRecord record = frame_record(job.frame, job.input, job.output, points, std::move(attributes), seconds, backend,
                                    started == started_.end() ? utc_timestamp() : started->second);
  record.part = job.part;
  manifest_->record(std::move(record));
  started_.erase({job.frame, job.part});
}

void FarmTask::frame_failed(const FrameJob& job, const Error& error) {
  if (!manifest_) return;
  const int status = dynamic_cast<const EnvironmentError*>(&error) ? 3 : 2;
  try {
    manifest_->record_failure(job.frame, job.part, job.input, status, one_line(error.what()));
  } catch (const Error&) {
    // The manifest could not be written either (a full disk): the task's own error is the news.
  }
}

}  // namespace probedeform
