#pragma once
// The deformation of one point file after another with one rig, whatever runs it: the
// command line's deform (which adds the frame loop, --check's comparison and the timings)
// and the library's Deformer. A file is planned (pipeline/file_plan.hpp), then deformed
// batch by batch on a backend (pipeline/backend.hpp); each batch's vectors and normals are
// written back as soon as they are deformed, the positions once all are (in a VDB file that
// moves the points). Saving the file is the caller's.
//
// A sequence that deforms one input at every frame passes the same KeptInput to each call:
// where a frame's rest positions and mask are the last frame's, bit for bit, the Vulkan
// backend finds them on the device (GpuDeformer::keep_input) and the frame sends only its
// probe records (and the vectors and normals the shader changes in place).
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "io/point_file.hpp"
#include "pipeline/attribute_check.hpp"
#include "pipeline/backend.hpp"
#include "pipeline/file_plan.hpp"
#include "rig/rig.hpp"
#include "util/huge_page_allocator.hpp"

namespace probedeform {

struct FileDeformation {
  double largest_distance = 0.0;    // between the backend and the second (0 without one)
  double diagonal = 0.0;            // of the input's bounding box, with a second backend
  double decompress_seconds = 0.0;  // a VDB file's arrays, where the loader left them compressed
  double move_seconds = 0.0;        // writing the positions back: re-bucketing, in a VDB file
  std::string isolated_warning;     // points left unchanged or computed in double, or empty
  AttributeCheck attributes;        // with a second backend: each deformed attribute against it
};

// The rest positions and mask of the last frame, held from one FileDeformer::deform call to
// the next at the same addresses, by which the device knows its copy. Only a frame of one
// batch (Backend::batch_points) is kept: the device holds a few chunks, not a large cloud. A
// frame whose rest positions or mask differ from the last one's, bit for bit, sends them
// again and is kept for the next. The buffers are FileDeformer's alone to touch.
struct KeptInput {
  HugePageVector<double> rest, mask;
  // Likewise the positions and mask of the points that a file's shared normals (OBJ's vn)
  // are deformed at.
  HugePageVector<double> hosts, host_mask;
};

class FileDeformer {
 public:
  // `rig_path` names the rig in errors about its probes.
  FileDeformer(Rig rig, std::string rig_path, FileOptions options);

  // Adds to `file` what the options write, then plans it. Throws InputError naming `path`.
  FilePlan plan(io::PointFile& file, const std::string& path) const;

  // Deforms `file` to the rig at `frame` on `backend`. With `second`, every batch is also
  // deformed there, and the largest distance between the two is measured; every deformed
  // attribute too (the typed ones deformed by the CPU reference in double, whatever
  // `second` is). `advance` is told the points of
  // each batch done. With `kept`, the rest positions and mask the last call with it sent
  // stay on a Vulkan `backend`'s device where they are this file's too (KeptInput). Throws
  // InputError naming `path` for a point deformed to a non-finite position, and for the
  // rig's errors at that frame.
  FileDeformation deform(io::PointFile& file, const FilePlan& plan, double frame, const std::string& path,
                         Backend& backend, Backend* second = nullptr,
                         const std::function<void(std::size_t)>& advance = {}, KeptInput* kept = nullptr) const;

  // What to say once, after the first file's plan: which backend auto chose, and what the
  // plan holds beyond positions, vectors and normals; each line as the command line prints
  // it ("probedeform: backend: ...", "probedeform: note: ...").
  static std::vector<std::string> notes(const FilePlan& plan, const Backend& backend, const std::string& path);

  const Rig& rig() const { return rig_; }
  const FileOptions& options() const { return options_; }

 private:
  Rig rig_;
  std::string rig_path_;
  FileOptions options_;
};

}  // namespace probedeform
