#pragma once
// probedeform as a library (docs/library.md): what `probedeform deform` does, for a
// program. Load a rig and a point file, deform the file's points to the rig at a frame on
// a backend chosen with the command line's fallback, and save it in any format:
//
//   namespace pd = probedeform::api;
//   const pd::Rig rig = pd::load_rig("rig.json");
//   pd::Points points = pd::load_points("cloud.ply");   // .ply .xyz .obj .off .vdb
//   pd::Deformer deformer(rig);                        // backend auto
//   deformer.deform(points, 12.0);
//   pd::save_points(points, "cloud.vdb");
//
// The attributes follow the deformation as on the command line (docs/math.md): vectors
// (v, up, ...) and normals by the backend, quaternions, matrices and Gaussian splats by
// each point's J and R_J; anything else is kept as it was. Every function throws
// probedeform::Error (probedeform/error.hpp) with a one-line message naming its subject;
// the messages name the options as the command line spells them (--vector, --attribute).
//
// The types live in probedeform::api; only the standard library is included.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "probedeform/error.hpp"
#include "probedeform/export.hpp"

namespace probedeform::api {

// The library's version, "MAJOR.MINOR.PATCH".
PROBEDEFORM_API std::string version();

// A rig file, read and checked (docs/rig.md). Copies share the one read.
class PROBEDEFORM_API Rig {
 public:
  std::size_t probe_count() const;
  double fps() const;
  const std::string& path() const;
  // The point attribute whose values scale the weights (weights.mask), where the rig names one.
  std::optional<std::string> mask_attribute() const;

  struct Impl;
  explicit Rig(std::shared_ptr<const Impl> impl);
  const Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

// Throws InputError naming the file and the key for a malformed rig, IoError for a
// missing one.
PROBEDEFORM_API Rig load_rig(const std::string& path);
// A rig from JSON text, read and checked as load_rig reads a file; `source` names it in
// messages and is its path(). Throws InputError naming `source` and the key.
PROBEDEFORM_API Rig parse_rig(const std::string& json_text, const std::string& source);

// A point file in memory, with every attribute it was read with.
class PROBEDEFORM_API Points {
 public:
  Points(Points&&) noexcept;
  Points& operator=(Points&&) noexcept;
  ~Points();

  std::size_t point_count() const;
  // x y z of every point, interleaved (3 * point_count() values).
  std::vector<double> positions() const;
  // The per-point attributes in file order, positions (x, y, z) included.
  std::vector<std::string> attribute_names() const;
  // One scalar attribute (point_count() values). InputError naming it where it is absent.
  std::vector<double> attribute(const std::string& name) const;
  // "ply", "xyz", "obj", "off" or "vdb": the format it was read from.
  std::string format() const;
  // The file it was read from, which messages name.
  const std::string& path() const;

  struct Impl;
  explicit Points(std::unique_ptr<Impl> impl);
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Reads any point format by its extension (case-insensitive): .ply, .xyz, .obj, .off, .vdb.
PROBEDEFORM_API Points load_points(const std::string& path);
// Points at `xyz` (x y z interleaved, 3 values a point) and nothing else, as an .xyz file
// named `name` would hold them. InputError naming `name` where the size is not 3 a point.
PROBEDEFORM_API Points make_points(const std::vector<double>& xyz, const std::string& name);
// Writes `points` in the format of `path`'s extension, replacing the file whole or not at
// all. The format read keeps every byte it can; another one is a conversion: to .ply,
// .xyz or .vdb (OBJ and OFF are written only from OBJ and OFF). InputError naming `path`
// where the format cannot hold an attribute.
PROBEDEFORM_API void save_points(const Points& points, const std::string& path);

struct DeformerOptions {
  // auto: a Vulkan GPU where there is one, else simd (the CPU's vector units); vulkan (any
  // Vulkan device, a CPU driver included), simd, or cpu (the double-precision reference).
  // An explicit vulkan without a usable device throws UnsupportedError.
  std::string backend = "auto";
  std::optional<std::string> device;          // the Vulkan device's name or index
  std::vector<std::string> vectors;           // these attributes are vectors too (v, up, ... are already)
  std::vector<std::string> attributes;        // "NAME=TYPE": point, vector, normal, quaternion, matrix, none
  bool splats = true;                         // false: a Gaussian splat's shape and colour are kept
  bool velocity_from_motion = false;          // v becomes the velocity of the deformation at the frame
  std::optional<std::string> write_jacobian;  // a new 3x3 attribute of this name: J per point
};

// One rig on one backend, for any number of files and frames.
class PROBEDEFORM_API Deformer {
 public:
  // Throws InputError for an unknown backend, UnsupportedError where the rig needs the
  // mesh deformer (harmonic weights) or an explicit vulkan has no device.
  Deformer(const Rig& rig, DeformerOptions options = {});
  Deformer(Deformer&&) noexcept;
  Deformer& operator=(Deformer&&) noexcept;
  ~Deformer();

  // Deforms every point of `points` (and its attributes) to the rig at `frame`. Throws
  // InputError naming the file for an attribute the options name and it lacks, or a point
  // deformed to a non-finite position; `points` is then partly deformed.
  void deform(Points& points, double frame);

  // Deforms with `rig` from now on, on the same backend with what it keeps from call to call
  // (a program that edits a rig: after each edit). Throws as the constructor does for a rig
  // it refuses.
  void set_rig(const Rig& rig);
  // Positions alone, in the caller's buffers, for points deformed again and again (an
  // editor's preview): `rest` (x y z interleaved) deformed to the rig at `frame` into
  // `deformed` (as many values, not aliasing `rest`), each point's weights scaled by its
  // `mask` value (one a point, clamped to [0, 1]; empty: none), as deform(points, frame)
  // moves a file's points at `rest` whose attribute the rig's weights.mask names holds
  // `mask`, to the same bits. Nothing else is read or written, nothing noted. Throws
  // InputError where the sizes do not match, for the rig's errors at `frame`, and for a
  // point deformed to a non-finite position ("point 17: ...", its index in `rest`).
  void deform_positions(const std::vector<double>& rest, const std::vector<double>& mask, double frame,
                        std::vector<double>& deformed);

  // What runs the deformation: "vulkan (NAME)", "simd (avx2, 8 threads)" or "cpu".
  std::string backend() const;
  // What the command line would print beside its result, one line each: which backend auto
  // chose and why, which attributes follow J and R_J, points left unchanged.
  std::vector<std::string> notes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One frame of a sequence: the rig's frame, the file read and the file written.
struct SequenceFrame {
  double frame = 1.0;
  std::string input;
  std::string output;
};

struct SequenceSummary {
  std::size_t frames = 0;  // written
  std::size_t points = 0;  // of every frame together
  std::string backend;
  std::vector<std::string> notes;
  // On the Vulkan backend (0 elsewhere), as deform --json's "gpu" counts them: the chunks
  // of points sent to the device, those of them that sent their rest positions and mask,
  // and those that found them there from the frame before. A frame of up to two chunks
  // (lavapipe: 4M points) whose rest positions and mask are the frame before's, bit for bit
  // (one input read at every frame), sends only the rig's records; one whose points differ
  // sends them again.
  std::size_t gpu_chunks = 0;
  std::size_t rest_uploads = 0;
  std::size_t rest_kept = 0;
};

// The frames of a sequence given as the command line gives them: `input` and `output` with
// frame tokens (####, $F, $F4, ${F4}, $FF; an input without one is read at every frame) and
// `frames` "A", "A-B" or "A-B:STEP". Throws InputError for a malformed token or range, a
// range whose output has no token, or a fractional frame where a token needs a whole one.
PROBEDEFORM_API std::vector<SequenceFrame> sequence_frames(const std::string& input, const std::string& output,
                                                           const std::string& frames);

// Every frame in turn on one backend: read, deformed, written. Every input is checked to
// exist before anything is written; an error stops the sequence, the frames before it are
// complete on disk. On the Vulkan backend the frames' points stay on the device while they
// do not change (SequenceSummary::rest_uploads), as in deform --frames; the results are
// the bits of deforming each frame alone.
PROBEDEFORM_API SequenceSummary deform_sequence(const Rig& rig, const std::vector<SequenceFrame>& frames,
                                                DeformerOptions options = {});

}  // namespace probedeform::api
