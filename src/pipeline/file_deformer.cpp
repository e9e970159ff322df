#include "pipeline/file_deformer.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <future>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>

#include "deform/non_finite_point.hpp"
#include "deform/point_isolation.hpp"
#include "deform/vertex_deformer.hpp"
#include "pipeline/bounds.hpp"
#include "pipeline/non_finite_match.hpp"
#include "pipeline/point_files.hpp"
#include "pipeline/typed_attributes.hpp"
#include "util/error.hpp"
#include "util/huge_page_allocator.hpp"
#include "vdb/vdb_point_file.hpp"

namespace probedeform {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// One batch of points: its rest positions and the attributes the deformer changes.
// Its buffers are reused from batch to batch.
struct Batch {
  std::size_t begin = 0, count = 0;
  HugePageVector<double> rest, mask, normals;
  HugePageVector<double> mask_read;  // the file's mask, before it is compared with `mask`
  std::vector<HugePageVector<double>> vectors;
  TypedBatch typed;  // what follows J and R_J: read only where the plan has any
  // Deformed by TypedBatch::deform_one_pass: `rest` is not copied (the positions are
  // deformed in place a piece at a time), and where typed.bind_normals bound the normals in
  // the file, `normals` is not used (each piece's are read and written there).
  bool one_pass = false, normals_bound = false;
};

bool same_bits(std::span<const double> a, std::span<const double> b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
}

// The typed attributes are bound in place where `in_place` (the backend that writes its
// batch), copied otherwise (--check's reference). With `one_pass_allowed` (the simd backend
// blending the frame's mode, no velocity from motion), a plan that TypedBatch::deform_one_pass
// takes is marked so, and its rest positions are not copied. Returns whether the rest
// positions and mask are those the batch held already, bit for bit (then left where they are).
bool read_batch(io::PointFile& file, const FilePlan& plan, std::span<const double> positions, std::size_t begin,
                std::size_t count, Batch& batch, bool in_place, bool one_pass_allowed = false) {
  batch.begin = begin;
  batch.count = count;
  if (!plan.typed.empty()) batch.typed.read(file, plan.typed, begin, count, in_place);
  batch.one_pass = one_pass_allowed && !plan.typed.empty() && batch.typed.float_splats_only(plan.typed);
  bool same = false;
  if (batch.one_pass) {
    batch.rest.clear();
  } else {
    const auto rest = positions.subspan(3 * begin, 3 * count);
    same = same_bits(rest, batch.rest);
    if (!same) batch.rest.assign(rest.begin(), rest.end());
  }
  if (plan.mask) {
    batch.mask_read.resize(count);
    file.read_scalar_range(*plan.mask, begin, batch.mask_read);
    if (!same_bits(batch.mask_read, batch.mask)) {
      std::swap(batch.mask, batch.mask_read);
      same = false;
    }
  } else if (!batch.mask.empty()) {
    batch.mask.clear();
    same = false;
  }
  batch.vectors.resize(plan.vectors.size());
  for (std::size_t i = 0; i < plan.vectors.size(); ++i) {
    batch.vectors[i].resize(3 * count);
    file.read_vec3_range(plan.vectors[i], begin, batch.vectors[i]);
  }
  batch.normals_bound = batch.one_pass && plan.normals && batch.typed.bind_normals(file, *plan.normals);
  if (plan.normals && !batch.normals_bound) {
    batch.normals.resize(3 * count);
    file.read_vec3_range(*plan.normals, begin, batch.normals);
  }
  return same;
}

void write_batch(io::PointFile& file, const FilePlan& plan, const Batch& batch) {
  for (std::size_t i = 0; i < plan.vectors.size(); ++i)
    file.write_vec3_range(plan.vectors[i], batch.begin, batch.vectors[i]);
  if (plan.normals && !batch.normals_bound) file.write_vec3_range(*plan.normals, batch.begin, batch.normals);
  if (!plan.typed.empty()) batch.typed.write(file, plan.typed);
}

// J and R_J of each point of the batch, then the typed attributes deformed with them: on the
// simd backend from its float kernel (lie; other modes on the reference, as their
// positions), else in double on the CPU reference (the Vulkan backend computes positions,
// vectors and normals only).
void deform_typed(Batch& batch, std::span<const double> deformed, const FilePlan& plan, const DeformFrame& frame,
                  const Backend& backend) {
  if (plan.typed.empty()) return;
  try {
    batch.typed.deform(plan.typed, frame, batch.rest, batch.mask, deformed, backend.simd());
  } catch (const NonFinitePointError& error) {
    throw error.offset_by(batch.begin);  // the point's index in its file
  }
}

// The names of what follows J and R_J, for the note that the CPU reference computes them.
std::string typed_names(const AttributePlan& typed) {
  std::string names;
  for (const TypedAttribute& a : typed.attributes) names += (names.empty() ? "" : ", ") + a.name;
  if (typed.splats) names += std::string(names.empty() ? "" : ", ") + "the splats' shapes and colours";
  return names;
}

// Errors about probes come from the maths ("probe 'tip': ..."); say which rig they are in.
DeformFrame frame_of(const Rig& rig, double frame, const std::string& rig_path) {
  try {
    return make_deform_frame(rig, frame);
  } catch (const InputError& error) {
    throw InputError(rig_path + ": " + error.what());
  }
}

// The rig prepared for one frame: at the frame, and half a frame either side for
// velocity_from_motion.
struct FrameMaps {
  DeformFrame frame;
  std::optional<DeformFrame> before, after;
};

FrameMaps maps_of(const Rig& rig, double frame, bool velocity_from_motion, const std::string& rig_path) {
  FrameMaps maps{frame_of(rig, frame, rig_path), std::nullopt, std::nullopt};
  if (velocity_from_motion) {
    maps.before = frame_of(rig, frame - 0.5, rig_path);
    maps.after = frame_of(rig, frame + 0.5, rig_path);
  }
  return maps;
}

// Deforms one batch: `deformed` (3 * count) gets the positions, and the batch's vectors and
// normals change in place (its typed attributes are deform_typed's).
void deform_batch(Batch& batch, std::span<double> deformed, const FilePlan& plan, const FrameMaps& maps, double fps,
                  Backend& backend) {
  PointBuffers points{batch.rest, deformed, batch.mask, {}, {}};
  for (auto& vectors : batch.vectors) points.vectors.push_back(vectors);
  if (plan.normals) points.normals.push_back(batch.normals);
  try {
    backend.deform_points(maps.frame, points);
    if (maps.before) {
      backend.add_motion_velocity(*maps.before, *maps.after, fps, batch.rest, batch.mask,
                                  batch.vectors[*plan.velocity]);
    }
  } catch (const NonFinitePointError& error) {
    throw error.offset_by(batch.begin);  // the point's index in its file
  }
}

// deform_batch and deform_typed of a one-pass batch (Batch::one_pass) in one kernel pass:
// `deformed` holds the rest positions, deformed in place.
void deform_one_pass(Batch& batch, std::span<double> deformed, const FilePlan& plan, const DeformFrame& frame,
                     Backend& backend) {
  const std::vector<std::span<double>> vectors(batch.vectors.begin(), batch.vectors.end());
  std::vector<std::span<double>> normals;
  if (plan.normals && !batch.normals_bound) normals.emplace_back(batch.normals);
  try {
    backend.count_isolated(
        batch.typed.deform_one_pass(plan.typed, frame, deformed, batch.mask, vectors, normals, *backend.simd()));
  } catch (const NonFinitePointError& error) {
    throw error.offset_by(batch.begin);  // the point's index in its file
  }
}

// The largest distance between two deformations of the same points: infinite where a
// point is NaN or infinite in one and not alike in the other (NaN in both is equal).
double largest_distance(std::span<const double> a, std::span<const double> b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); i += 3) {
    unsigned flags = 0;
    const double d = point_distance(a.subspan(i, 3), b.subspan(i, 3), flags);
    if (flags & kNonFiniteDifference) return std::numeric_limits<double>::infinity();
    largest = std::max(largest, d);
  }
  return largest;
}

// --check beyond the positions: the batch's vectors, normals and typed attributes against
// the reference's (its typed attributes deformed here, by the CPU reference in double, at
// the reference's positions `deformed`).
void check_attributes(const Batch& batch, Batch& reference, std::span<const double> deformed, const FilePlan& plan,
                      const DeformFrame& frame, AttributeCheck& check) {
  const auto compare = [&](const AttributeTriple& names, std::span<const double> ours, std::span<const double> theirs) {
    const std::size_t attribute = check.attribute(names[0] + " " + names[1] + " " + names[2], CheckMeasure::Magnitude);
    for (std::size_t i = 0; i < batch.count; ++i) {
      check.add(attribute, batch.begin + i, ours.subspan(3 * i, 3), theirs.subspan(3 * i, 3));
    }
  };
  for (std::size_t v = 0; v < plan.vectors.size(); ++v)
    compare(plan.vectors[v], batch.vectors[v], reference.vectors[v]);
  if (plan.normals) compare(*plan.normals, batch.normals, reference.normals);
  if (plan.typed.empty()) return;
  try {
    reference.typed.deform(plan.typed, frame, reference.rest, reference.mask, deformed, nullptr);
  } catch (const NonFinitePointError& error) {
    throw error.offset_by(reference.begin);
  }
  batch.typed.compare(plan.typed, reference.typed, check);
}

// The Vulkan backend keeps its input on the device for the calls of a kept batch (and of a
// kept file's shared normals' hosts), and for no other (a later call's arrays might take
// the addresses of freed ones). Where the batch's rest positions or mask changed since the
// last frame, what the device holds of them goes first: the same buffers may hold other
// values now.
class KeepingInput {
 public:
  KeepingInput(Backend& backend, bool keep, bool same_input, std::span<const double> rest, std::span<const double> mask)
      : gpu_(keep ? backend.gpu() : nullptr) {
    if (gpu_ == nullptr) return;
    if (!same_input) gpu_->forget_input(rest, mask);
    gpu_->keep_input(true);
  }
  KeepingInput(const KeepingInput&) = delete;
  KeepingInput& operator=(const KeepingInput&) = delete;
  ~KeepingInput() {
    if (gpu_ != nullptr) gpu_->keep_input(false);
  }

 private:
  gpu::GpuDeformer* gpu_;
};

// Normals shared by index (OBJ's vn) follow J^-T at the point each is first used with:
// deformed as normals of points at those points' rest positions. With `kept`, those
// positions and their mask stay on a Vulkan backend's device as the batch's do (KeptInput).
void deform_indexed_normals(io::PointFile& file, const FilePlan& plan, std::span<const double> rest,
                            const DeformFrame& frame, Backend& backend, KeptInput* kept) {
  io::PointFile::IndexedNormals shared = file.indexed_normals();
  if (shared.xyz.empty()) return;
  HugePageVector<double> hosts(shared.xyz.size()), mask;
  std::vector<double> deformed(shared.xyz.size());
  const std::vector<double> point_mask = plan.mask ? file.read_scalar(*plan.mask) : std::vector<double>{};
  if (plan.mask) mask.assign(shared.host.size(), 0.0);
  for (std::size_t k = 0; k < shared.host.size(); ++k) {
    // A normal no face uses is deformed at the origin and then put back unchanged.
    if (shared.host[k] == io::PointFile::kNoHost) continue;
    std::copy_n(rest.begin() + 3 * static_cast<std::ptrdiff_t>(shared.host[k]), 3,
                hosts.begin() + 3 * static_cast<std::ptrdiff_t>(k));
    if (plan.mask) mask[k] = point_mask[shared.host[k]];
  }
  const bool same_input = kept != nullptr && same_bits(hosts, kept->hosts) && same_bits(mask, kept->host_mask);
  if (kept != nullptr && !same_input) {
    std::swap(hosts, kept->hosts);
    std::swap(mask, kept->host_mask);
  }
  const std::span<const double> at = kept != nullptr ? kept->hosts : hosts;
  const std::span<const double> at_mask = kept != nullptr ? kept->host_mask : mask;
  std::vector<double> normals = shared.xyz;
  try {
    const KeepingInput keeping(backend, kept != nullptr, same_input, at, at_mask);
    backend.deform_points(frame, PointBuffers{at, deformed, at_mask, {}, {normals}});
  } catch (const NonFinitePointError& error) {
    throw NonFinitePointError(shared.host[error.point()], error.result(), error.probe());
  }
  (void)backend.take_isolated_points();  // the hosts are counted with the batches
  for (std::size_t k = 0; k < shared.host.size(); ++k) {
    if (shared.host[k] == io::PointFile::kNoHost) std::copy_n(shared.xyz.begin() + 3 * k, 3, normals.begin() + 3 * k);
  }
  file.write_indexed_normals(normals);
}

// Whether the file's positions stay where they lie: every batch takes the one pass, and the
// positions are float or double values of the file (a PLY file's) that each piece reads and
// writes there (TypedBatch::bind_positions), instead of a whole-file buffer filled before
// (fresh memory, its pages zeroed on one core) and written back after. Probed on the first
// point: the binding is the properties', the same for every batch.
bool positions_in_file(io::PointFile& file, const FilePlan& plan, bool one_pass_allowed) {
  if (!one_pass_allowed || plan.typed.empty() || file.point_count() == 0) return false;
  TypedBatch probe;
  probe.read(file, plan.typed, 0, 1);
  return probe.float_splats_only(plan.typed) && probe.bind_positions(file, kPositionNames) &&
         file.indexed_normals().xyz.empty();
}

// Every point of `file`, batch by batch. `prepared` is the backends' pipeline compile,
// waited for before the first batch. With `kept` and a Vulkan backend, a file of one batch
// takes its rest positions and mask buffers from `kept` and leaves them there.
FileDeformation deform_points_of(io::PointFile& file, const FilePlan& plan, const FrameMaps& maps, double fps,
                                 Backend& backend, Backend* second, std::future<void>& prepared,
                                 const std::function<void(std::size_t)>& advance, KeptInput* kept) {
  const std::size_t n = file.point_count();
  // One kernel pass for the float splat plan: the simd backend blending the frame's mode
  // itself, no second deformation (velocity from motion) after the positions, and no
  // --check (which compares the batch's normals buffer).
  const bool one_pass_allowed =
      backend.is_simd() && simd::SimdDeformer::blends(maps.frame.blend) && !maps.before && second == nullptr;
  const bool in_file = positions_in_file(file, plan, one_pass_allowed);
  HugePageVector<double> positions(in_file ? 0 : 3 * n);  // rest, then deformed in place
  if (!in_file) {
    file.read_vec3_range(kPositionNames, 0, positions);
    deform_indexed_normals(file, plan, positions, maps.frame, backend, kept);
  }
  const std::size_t batch_points = backend.batch_points();
  FileDeformation result;
  if (second) result.diagonal = bounds_of(positions).diagonal();
  {  // the batch buffers are freed before the move, which needs memory of its own
    HugePageVector<double> reference;
    Batch batch, reference_batch;
    // The last frame's buffers, lent to the batch and given back after it (a failure leaves
    // `kept` empty: nothing stale behind).
    const bool keeps = kept != nullptr && backend.is_vulkan() && n <= batch_points;
    if (keeps) {
      std::swap(batch.rest, kept->rest);
      std::swap(batch.mask, kept->mask);
    }
    for (std::size_t begin = 0; begin < n; begin += batch_points) {
      const std::size_t count = std::min(batch_points, n - begin);
      const bool same_input = read_batch(file, plan, positions, begin, count, batch, true, one_pass_allowed);
      if (in_file && !(batch.one_pass && batch.typed.bind_positions(file, kPositionNames))) {
        throw std::logic_error("FileDeformer: a batch's positions are not where the first point's are");
      }
      // Before the in-place vectors, normals and typed attributes change.
      if (second) read_batch(file, plan, positions, begin, count, reference_batch, false);
      if (prepared.valid()) prepared.get();
      const auto deformed = in_file ? std::span<double>() : std::span(positions).subspan(3 * begin, 3 * count);
      if (batch.one_pass) {
        deform_one_pass(batch, deformed, plan, maps.frame, backend);
      } else {
        {
          const KeepingInput keeping(backend, keeps, same_input, batch.rest, batch.mask);
          deform_batch(batch, deformed, plan, maps, fps, backend);
        }
        deform_typed(batch, deformed, plan, maps.frame, backend);
      }
      if (second) {
        reference.resize(3 * count);
        deform_batch(reference_batch, reference, plan, maps, fps, *second);
        result.largest_distance = std::max(result.largest_distance, largest_distance(deformed, reference));
        check_attributes(batch, reference_batch, reference, plan, maps.frame, result.attributes);
      }
      write_batch(file, plan, batch);
      if (advance) advance(count);
    }
    if (keeps) {
      std::swap(batch.rest, kept->rest);
      std::swap(batch.mask, kept->mask);
    }
  }
  if (in_file) return result;  // written already
  const auto move_start = Clock::now();
  file.write_positions(std::move(positions));
  result.move_seconds = seconds_since(move_start);
  return result;
}

}  // namespace

FileDeformer::FileDeformer(Rig rig, std::string rig_path, FileOptions options)
    : rig_(std::move(rig)), rig_path_(std::move(rig_path)), options_(std::move(options)) {}

FilePlan FileDeformer::plan(io::PointFile& file, const std::string& path) const {
  add_written_attributes(file, options_, path);
  return plan_file(file, rig_, options_, path);
}

FileDeformation FileDeformer::deform(io::PointFile& file, const FilePlan& plan, double frame, const std::string& path,
                                     Backend& backend, Backend* second, const std::function<void(std::size_t)>& advance,
                                     KeptInput* kept) const {
  const FrameMaps maps = maps_of(rig_, frame, options_.velocity_from_motion, rig_path_);
  // The device's pipeline compile (about a second on lavapipe) overlaps reading the points.
  std::future<void> prepared = std::async(std::launch::async, [&] {
    for (Backend* b : {&backend, second}) {
      if (b) b->prepare(maps.frame, plan.mask.has_value(), plan.vectors.size(), plan.normals ? 1 : 0);
    }
  });
  double decompress_seconds = 0.0;
  if (auto* cache = dynamic_cast<vdb::VdbPointFile*>(&file)) {
    const auto decompress_start = Clock::now();
    naming_file(path, [&] { cache->decompress(); });  // a no-op when the loader already did it
    decompress_seconds = seconds_since(decompress_start);
  }
  FileDeformation result = [&] {
    try {
      return deform_points_of(file, plan, maps, rig_.fps, backend, second, prepared, advance, kept);
    } catch (const NonFinitePointError& error) {
      throw InputError(path + ": " + error.what());
    }
  }();
  result.decompress_seconds = decompress_seconds;
  result.isolated_warning = isolated_points_warning(path, backend.take_isolated_points());
  return result;
}

std::vector<std::string> FileDeformer::notes(const FilePlan& plan, const Backend& backend, const std::string& path) {
  std::vector<std::string> lines;
  if (!backend.choice_note().empty()) lines.push_back(backend.choice_note());
  if (plan.typed.splats) {
    lines.push_back("probedeform: note: " + path + ": Gaussian splats, SH degree " +
                    std::to_string(plan.typed.splats->degree) +
                    ": their covariances and colours follow the deformation (--splats off carries them unchanged)");
  }
  // simd computes them itself (lie; its note says where another mode runs on the reference).
  if (!plan.typed.empty() && backend.is_vulkan()) {
    lines.push_back("probedeform: note: " + typed_names(plan.typed) + ": J and R_J come from the CPU reference (" +
                    backend.description() + " deforms positions, vectors and normals)");
  }
  return lines;
}

}  // namespace probedeform
