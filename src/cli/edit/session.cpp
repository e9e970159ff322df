#include "cli/edit/session.hpp"

#include <algorithm>
#include <ostream>
#include <random>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include "api/handles.hpp"
#include "deform/deform_frame.hpp"
#include "deform/non_finite_point.hpp"
#include "deform/point_scale.hpp"
#include "math/probe.hpp"
#include "probedeform/probedeform.hpp"
#include "rig/rig.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "weights/point_weights.hpp"

namespace probedeform::edit {

namespace {

// Points a chunk of the weights' loop: enough to outweigh a task's cost at 2 probes.
constexpr std::size_t kWeightChunk = 16384;

std::vector<float> to_floats(const std::vector<double>& values) { return {values.begin(), values.end()}; }

// The polygons fanned into triangles (corner 0, k - 1, k), as the mesh deformer takes them.
std::vector<std::uint32_t> fanned_triangles(const io::Polygons& polygons) {
  std::vector<std::uint32_t> triangles;
  for (std::size_t p = 0; p < polygons.size(); ++p) {
    const std::uint32_t* corner = polygons.indices.data() + polygons.offsets[p];
    for (std::size_t k = 2; k < polygons.corners(p); ++k)
      triangles.insert(triangles.end(), {corner[0], corner[k - 1], corner[k]});
  }
  return triangles;
}

nlohmann::json row_major(const Mat4& m) {
  nlohmann::json out = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.push_back(m(r, c));
  }
  return out;
}

}  // namespace

std::vector<std::size_t> stratified_subset(std::size_t count, std::size_t budget) {
  std::vector<std::size_t> indices;
  if (count <= budget) {
    indices.resize(count);
    for (std::size_t i = 0; i < count; ++i) indices[i] = i;
    return indices;
  }
  std::mt19937_64 random(20140801);  // fixed: the same subset every run
  indices.reserve(budget);
  for (std::size_t s = 0; s < budget; ++s) {
    // Stratum s is [s·count/budget, (s+1)·count/budget), never empty since count > budget
    // (the products stay below 2^64 for any cache under 9e12 points at the default budget).
    const std::size_t begin = s * count / budget, end = (s + 1) * count / budget;
    indices.push_back(begin + std::uniform_int_distribution<std::size_t>(0, end - begin - 1)(random));
  }
  return indices;
}

Session::Session(std::string rig_path, std::string input_path, std::size_t budget)
    : rig_path_(std::move(rig_path)), input_path_(std::move(input_path)) {
  rig_text_ = read_rig_text(rig_path_);
  const api::Rig rig = api::parse_rig(rig_text_, rig_path_);
  const api::Points points = api::load_points(input_path_);
  input_points_ = points.point_count();
  subset_ = stratified_subset(input_points_, budget);
  const std::vector<double> all = points.positions();
  rest_.resize(3 * subset_.size());
  for (std::size_t i = 0; i < subset_.size(); ++i) {
    std::copy_n(all.begin() + static_cast<std::ptrdiff_t>(3 * subset_[i]), 3,
                rest_.begin() + static_cast<std::ptrdiff_t>(3 * i));
  }
  deformed_.resize(rest_.size());
  attributes_ = points.attribute_names();
  // The rig's mask now, while the points are read (another one is read when a rig names it).
  if (const auto mask = rig.mask_attribute(); mask && has_attribute(*mask)) keep_mask(points, *mask);
  if (subset_.size() == input_points_) triangles_ = fanned_triangles(points.impl().file->polygons());
}

std::vector<float> Session::rest_positions() const { return to_floats(rest_); }

bool Session::has_attribute(const std::string& name) const {
  return std::find(attributes_.begin(), attributes_.end(), name) != attributes_.end();
}

void Session::keep_mask(const api::Points& all, const std::string& name) {
  const std::vector<double> values = all.attribute(name);
  std::vector<double>& kept = masks_[name];
  kept.resize(subset_.size());
  for (std::size_t i = 0; i < subset_.size(); ++i) kept[i] = values[subset_[i]];
}

const std::vector<double>& Session::mask_values(const api::Rig& rig) {
  static const std::vector<double> none;
  const std::optional<std::string> name = rig.mask_attribute();
  if (!name) return none;
  if (!has_attribute(*name)) {  // known without reading INPUT again
    throw InputError(input_path_ + ": the rig's weights.mask names attribute '" + *name +
                     "', which this file does not have");
  }
  if (!masks_.contains(*name)) keep_mask(api::load_points(input_path_), *name);
  return masks_.at(*name);
}

Session::Floats Session::preview(const std::string& rig_json, double frame) {
  const api::Rig rig = api::parse_rig(rig_json, rig_path_);
  const std::lock_guard lock(mutex_);
  if (deformer_) {
    deformer_->set_rig(rig);
  } else {  // made by the first request: a rig the deformer refuses still opens the editor
    api::DeformerOptions options;
    options.backend = "simd";
    deformer_ = std::make_unique<api::Deformer>(rig, options);
  }
  try {
    deformer_->deform_positions(rest_, mask_values(rig), frame, deformed_);
  } catch (const NonFinitePointError& error) {  // named as deform names it: by its index in INPUT
    throw InputError(input_path_ + ": " +
                     NonFinitePointError(subset_[error.point()], error.result(), error.probe()).what());
  }
  const std::shared_ptr<std::vector<float>> floats = previews_.take(deformed_.size());
  std::transform(deformed_.begin(), deformed_.end(), floats->begin(), [](double x) { return static_cast<float>(x); });
  return floats;
}

Session::Floats Session::weights(const std::string& rig_json, double frame, std::size_t probe) {
  const api::Rig parsed = api::parse_rig(rig_json, rig_path_);
  const Rig& rig = parsed.impl().rig;
  if (probe >= rig.probes.size()) {
    throw InputError("probe " + std::to_string(probe) + ": the rig has " + std::to_string(rig.probes.size()));
  }
  const DeformFrame deform_frame = make_deform_frame(rig, frame);
  const std::lock_guard lock(mutex_);
  const std::vector<double>& mask = mask_values(parsed);
  const std::size_t n = subset_.size(), count = deform_frame.weight_probes.size();
  const std::shared_ptr<std::vector<float>> values = weights_.take(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kWeightChunk),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      std::vector<double> scratch(count), weights(count);
                      for (std::size_t v = range.begin(); v < range.end(); ++v) {
                        const Vec3 x(rest_[3 * v], rest_[3 * v + 1], rest_[3 * v + 2]);
                        point_weights(rig.weights.rotation, deform_frame.weight_probes, x,
                                      point_scale(deform_frame, mask, v), scratch, weights);
                        (*values)[v] = static_cast<float>(weights[probe]);
                      }
                    });
  return values;
}

std::string Session::probe_frames(const std::string& rig_json, double frame) const {
  const Rig rig = parse_rig(rig_json, rig_path_);
  const std::vector<ProbeAtFrame> posed = evaluate_rig(rig, frame);
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < rig.probes.size(); ++i) {
    const Mat4& rest = rig.probes[i].rest;
    out.push_back({{"name", rig.probes[i].name},
                   {"rest", row_major(rest)},
                   {"posed", row_major(compose(posed[i].parameters) * rest)}});  // M = A M0
  }
  return out.dump();
}

void Session::save(const std::string& rig_json) {
  (void)api::parse_rig(rig_json, rig_path_);
  const std::lock_guard lock(save_mutex_);
  write_file_atomically(rig_path_, [&](std::ostream& out) { out << rig_json; });
}

}  // namespace probedeform::edit
