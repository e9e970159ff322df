#include <filesystem>
#include <sstream>
#include <utility>

#include "api/handles.hpp"
#include "pipeline/backend.hpp"
#include "pipeline/file_deformer.hpp"
#include "pipeline/frame_pattern.hpp"
#include "pipeline/point_files.hpp"
#include "util/error.hpp"

namespace probedeform::api {

namespace {

FileOptions file_options(const DeformerOptions& options) {
  return {options.vectors, options.attributes, options.splats, options.velocity_from_motion, options.write_jacobian};
}

// The mesh deformer (harmonic weights) needs a mesh solve the point deformer does not do.
void check_point_rig(const Rig& rig) {
  const WeightConfig& weights = rig.impl().rig.weights;
  for (const WeightSettings* settings : {&weights.rotation, &weights.stretch, &weights.translation}) {
    if (settings->falloff == Falloff::Harmonic) {
      throw UnsupportedError(rig.path() +
                             ": harmonic weights need the mesh deformer, which the library does not offer"
                             " (probedeform deform runs it)");
    }
  }
}

BackendRequest backend_request(const DeformerOptions& options) {
  std::optional<std::string> name;
  if (options.backend != "auto") name = options.backend;
  return {name, options.device};
}

// What a Deformer holds: one backend, the rig and its options, and the notes so far.
// deform_sequence takes one of its own, to pass its frames a KeptInput.
struct Session {
  // Where the backends write their notes; before `backend`, which keeps a pointer to it.
  std::ostringstream log;
  Backend backend;
  FileDeformer file_deformer;
  std::vector<std::string> notes;
  bool planned = false;  // the plan's notes are said for the first file only
  std::string rig_path;  // what messages about the rig's probes name

  // Throws as Deformer's constructor says.
  Session(const Rig& rig, const DeformerOptions& options)
      : backend(Backend::choose(checked_request(rig, options), log)),
        file_deformer(rig.impl().rig, rig.path(), file_options(options)),
        rig_path(rig.path()) {
    take_log();
  }

  // Deformer::deform; with `kept`, the rest positions and mask stay on a Vulkan device for
  // the next call with it (FileDeformer::deform).
  void deform(Points& points, double frame, KeptInput* kept) {
    io::PointFile& file = *points.impl().file;
    const std::string& path = points.path();
    const FilePlan plan = file_deformer.plan(file, path);
    if (!planned) {
      for (std::string& note : FileDeformer::notes(plan, backend, path)) notes.push_back(std::move(note));
      planned = true;
    }
    try {
      const FileDeformation result = file_deformer.deform(file, plan, frame, path, backend, nullptr, {}, kept);
      take_log();
      if (!result.isolated_warning.empty()) notes.push_back("probedeform: warning: " + result.isolated_warning);
    } catch (...) {
      take_log();
      throw;
    }
  }

  // The lines the backends wrote since the last call, appended to the notes.
  void take_log() {
    std::istringstream lines(log.str());
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty()) notes.push_back(line);
    }
    log.str("");
  }

 private:
  static BackendRequest checked_request(const Rig& rig, const DeformerOptions& options) {
    BackendRequest request = backend_request(options);
    Backend::check_name(request.backend);
    check_point_rig(rig);
    return request;
  }
};

}  // namespace

struct Deformer::Impl : Session {
  using Session::Session;
};

Deformer::Deformer(const Rig& rig, DeformerOptions options) : impl_(std::make_unique<Impl>(rig, options)) {}

Deformer::Deformer(Deformer&&) noexcept = default;
Deformer& Deformer::operator=(Deformer&&) noexcept = default;
Deformer::~Deformer() = default;

void Deformer::deform(Points& points, double frame) { impl_->deform(points, frame, nullptr); }

void Deformer::set_rig(const Rig& rig) {
  check_point_rig(rig);
  Impl& impl = *impl_;
  impl.file_deformer = FileDeformer(rig.impl().rig, rig.path(), impl.file_deformer.options());
  impl.rig_path = rig.path();
}

void Deformer::deform_positions(const std::vector<double>& rest, const std::vector<double>& mask, double frame,
                                std::vector<double>& deformed) {
  const std::size_t n = rest.size() / 3;
  if (rest.size() % 3 != 0 || deformed.size() != rest.size() || (!mask.empty() && mask.size() != n)) {
    throw InputError("deform_positions: " + std::to_string(rest.size()) + " rest coordinates, " +
                     std::to_string(deformed.size()) + " deformed, " + std::to_string(mask.size()) +
                     " mask values: expected 3N, 3N and N or none");
  }
  Impl& impl = *impl_;
  const DeformFrame deform_frame = [&] {
    try {
      return make_deform_frame(impl.file_deformer.rig(), frame);
    } catch (const InputError& error) {
      throw InputError(impl.rig_path + ": " + error.what());  // as deform names the rig
    }
  }();
  impl.backend.prepare(deform_frame, !mask.empty(), 0, 0);
  impl.backend.deform_points(deform_frame, PointBuffers{rest, deformed, mask, {}, {}});
  impl.take_log();
  (void)impl.backend.take_isolated_points();  // nothing noted: the caller calls again and again
}

std::string Deformer::backend() const { return impl_->backend.description(); }

std::vector<std::string> Deformer::notes() const { return impl_->notes; }

std::vector<SequenceFrame> sequence_frames(const std::string& input, const std::string& output,
                                           const std::string& frames) {
  const FramePattern input_pattern(input), output_pattern(output);
  const std::vector<int> numbers = parse_frame_range(frames).frames();
  if (numbers.size() > 1 && !output_pattern.is_sequence()) {
    throw InputError(output + ": a frame range needs a frame token (#### or $F4) in the output path");
  }
  std::vector<SequenceFrame> sequence;
  for (int f : numbers) sequence.push_back({double(f), input_pattern.path_for(f), output_pattern.path_for(f)});
  return sequence;
}

SequenceSummary deform_sequence(const Rig& rig, const std::vector<SequenceFrame>& frames, DeformerOptions options) {
  for (const SequenceFrame& frame : frames) {
    if (!std::filesystem::exists(frame.input)) throw IoError(frame.input + ": cannot open: No such file or directory");
    (void)format_of_path(frame.output);
  }
  Session session(rig, options);
  // The frames' rest positions and mask stay on a Vulkan device while they are the frame
  // before's, bit for bit; a frame whose points differ sends them.
  KeptInput kept;
  SequenceSummary summary;
  for (const SequenceFrame& frame : frames) {
    Points points = load_points(frame.input);
    session.deform(points, frame.frame, &kept);
    save_points(points, frame.output);
    ++summary.frames;
    summary.points += points.point_count();
  }
  summary.backend = session.backend.description();
  summary.notes = session.notes;
  if (const gpu::GpuDeformer* gpu = session.backend.gpu()) {
    summary.gpu_chunks = gpu->timings().chunks;
    summary.rest_uploads = gpu->timings().rest_uploads;
    summary.rest_kept = gpu->timings().rest_kept;
  }
  return summary;
}

}  // namespace probedeform::api
