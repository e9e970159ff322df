#include "cli/farm_task.hpp"

#include <cstdio>

#include "cli/frame_chunk.hpp"
#include "pipeline/frame_pattern.hpp"
#include "pipeline/one_line.hpp"

namespace probedeform {

namespace {

// The job's sequence as the manifest records it (none for a single file).
std::optional<ManifestSequence> sequence_of(const DeformOptions& options) {
  if (!options.frames) return std::nullopt;
  const FrameRange range = parse_frame_range(*options.frames);
  return ManifestSequence{range.first, range.last, range.step, options.input, options.output};
}

// Without a manifest, an output is complete when its header reads and its length is the
// header's (a text format: a regular file).
bool output_whole(const FrameJob& job) {
  try {
    check_frame_headers({FrameJob{job.frame, job.output, job.output}});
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
  if (options.manifest) manifest_.emplace(*options.manifest, sequence_of(options));
  std::vector<double> skipped;
  for (std::size_t i = begin; i < end; ++i) {
    const FrameJob& job = all[i];
    const bool complete =
        options.skip_existing &&
        (manifest_ ? manifest_->complete_record(job.frame, job.output) != nullptr : output_whole(job));
    if (complete) {
      skipped.push_back(job.frame);
    } else {
      jobs_.push_back(job);
    }
  }
  if (begin == end && options.chunk) {
    log << "probedeform: note: --chunk " << *options.chunk << ": no frames in this chunk (" << all.size()
        << " frames in all)\n";
  }
  if (!skipped.empty()) {
    log << "probedeform: note: --skip-existing: " << skipped.size() << " of " << end - begin
        << " frames already complete, left alone: " << frame_runs(skipped) << '\n';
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
  if (manifest_) started_[job.frame] = utc_timestamp();
}

void FarmTask::frame_written(const FrameJob& job, std::uint64_t points, std::vector<std::string> attributes,
                             double seconds, const std::string& backend) {
  if (!manifest_) return;
  const auto started = started_.find(job.frame);
  manifest_->record(frame_record(job.frame, job.input, job.output, points, std::move(attributes), seconds, backend,
                                 started == started_.end() ? utc_timestamp() : started->second));
  started_.erase(job.frame);
}

void FarmTask::frame_failed(const FrameJob& job, const Error& error) {
  if (!manifest_) return;
  const int status = dynamic_cast<const EnvironmentError*>(&error) ? 3 : 2;
  try {
    manifest_->record_failure(job.frame, job.input, status, one_line(error.what()));
  } catch (const Error&) {
    // The manifest could not be written either (a full disk): the task's own error is the news.
  }
}

}  // namespace probedeform
