#pragma once
// What the editor's page works on, without the HTTP around it (src/cli/edit/server.hpp): the
// rig as read, a preview subset of the input's points, and the operations the page asks for
// with the rig it is editing (JSON text, checked as `deform` reads a rig file each time).
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cli/edit/float_buffers.hpp"
#include "probedeform/probedeform.hpp"

namespace probedeform::edit {

// The preview's largest subset: what a browser draws and the server deforms at interactive rates.
inline constexpr std::size_t kPreviewBudget = 2'000'000;

// The indices, ascending, of at most `budget` of `count` points: all of them when they fit,
// else the range cut into `budget` equal strata and one point drawn in each (a fixed seed: the
// same subset every run), so that a cache written in spatial order stays covered everywhere.
std::vector<std::size_t> stratified_subset(std::size_t count, std::size_t budget);

class Session {
 public:
  // Reads RIG (checked) and INPUT (any point format); throws probedeform::Error naming either.
  Session(std::string rig_path, std::string input_path, std::size_t budget = kPreviewBudget);

  const std::string& rig_path() const { return rig_path_; }
  const std::string& input_path() const { return input_path_; }
  const std::string& rig_text() const { return rig_text_; }  // the file as read
  std::size_t input_points() const { return input_points_; }
  const std::vector<std::size_t>& subset() const { return subset_; }
  // x y z of each subset point, as floats (what the page draws at rest).
  std::vector<float> rest_positions() const;
  // The input's faces fanned into triangles, 3 indices into the subset each: where the input
  // is a mesh (OBJ, OFF, PLY with faces) and the subset holds every point; else empty.
  const std::vector<std::uint32_t>& triangles() const { return triangles_; }

  // An answer of float32 values, little-endian as the page reads them (the machine's order on
  // every machine this builds for, x86-64 and arm64), in one of the session's kept buffers: it
  // goes back to them when its last copy is dropped (cli/edit/float_buffers.hpp), so that the
  // server sends straight from it and the next answer writes into the same memory.
  using Floats = std::shared_ptr<const std::vector<float>>;

  // The subset deformed by the rig `rig_json` at `frame`, x y z a point, on the simd backend
  // through the library's facade: what `probedeform deform --backend simd` writes for them,
  // bit for bit, a weights.mask's attribute read from INPUT. One Deformer serves every call
  // (Deformer::set_rig, deform_positions into kept buffers); calls take turns.
  // Throws probedeform::Error for a rig that deform would refuse.
  Floats preview(const std::string& rig_json, double frame);
  // Probe `probe`'s weight at each subset point (the rotation component's, with the mask and
  // the envelope), one value a point.
  Floats weights(const std::string& rig_json, double frame, std::size_t probe);
  // Each probe's rest and posed frame at `frame`, as JSON:
  // [{"name": N, "rest": [16 numbers, row-major], "posed": [16]}, ...].
  std::string probe_frames(const std::string& rig_json, double frame) const;
  // Checks `rig_json` as `deform` reads a rig, then writes it over the rig file, whole or
  // not at all (util/atomic_file.hpp). Nothing else is ever written.
  void save(const std::string& rig_json);

 private:
  // The subset's values of the attribute `rig` masks its weights with (none: empty), read
  // from INPUT the first time a name is asked for. Precondition: mutex_ held.
  const std::vector<double>& mask_values(const api::Rig& rig);
  // Whether INPUT has the per-point attribute `name`.
  bool has_attribute(const std::string& name) const;
  // The subset's values of `all`'s attribute `name` (one it has), into masks_.
  void keep_mask(const api::Points& all, const std::string& name);

  std::string rig_path_, input_path_, rig_text_;
  std::size_t input_points_ = 0;
  std::vector<std::size_t> subset_;
  std::vector<double> rest_;             // 3 per subset point
  std::vector<std::string> attributes_;  // INPUT's per-point attributes, in file order
  std::vector<std::uint32_t> triangles_;
  std::mutex mutex_;  // one preview or weights call at a time: they share what follows
  std::unique_ptr<api::Deformer> deformer_;
  std::vector<double> deformed_;                      // 3 per subset point
  std::map<std::string, std::vector<double>> masks_;  // by attribute name, 1 per subset point
  FloatBuffers previews_, weights_;                   // what preview and weights answer in
  std::mutex save_mutex_;
};

}  // namespace probedeform::edit
