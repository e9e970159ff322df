#include "cli/edit/session.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "deform/deform_frame.hpp"
#include "math/probe.hpp"
#include "probedeform/probedeform.hpp"
#include "rig/rig.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "weights/point_weights.hpp"

namespace probedeform::edit {

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<float> to_floats(const std::vector<double>& values) { return {values.begin(), values.end()}; }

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
  rig_text_ = read_text(rig_path_);
  (void)api::parse_rig(rig_text_, rig_path_);
  const api::Points points = api::load_points(input_path_);
  input_points_ = points.point_count();
  subset_ = stratified_subset(input_points_, budget);
  const std::vector<double> all = points.positions();
  rest_.resize(3 * subset_.size());
  for (std::size_t i = 0; i < subset_.size(); ++i) {
    std::copy_n(all.begin() + static_cast<std::ptrdiff_t>(3 * subset_[i]), 3,
                rest_.begin() + static_cast<std::ptrdiff_t>(3 * i));
  }
}

std::vector<float> Session::rest_positions() const { return to_floats(rest_); }

std::vector<float> Session::preview(const std::string& rig_json, double frame) const {
  const api::Rig rig = api::parse_rig(rig_json, rig_path_);
  api::DeformerOptions options;
  options.backend = "simd";
  api::Deformer deformer(rig, options);
  api::Points points = api::make_points(rest_, input_path_);
  deformer.deform(points, frame);
  return to_floats(points.positions());
}

std::vector<float> Session::weights(const std::string& rig_json, double frame, std::size_t probe) const {
  const Rig rig = parse_rig(rig_json, rig_path_);
  if (probe >= rig.probes.size()) {
    throw InputError("probe " + std::to_string(probe) + ": the rig has " + std::to_string(rig.probes.size()));
  }
  const DeformFrame deform_frame = make_deform_frame(rig, frame);
  const std::size_t n = subset_.size(), count = deform_frame.weight_probes.size();
  std::vector<double> scratch(count), weights(count);
  std::vector<float> values(n);
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3 x(rest_[3 * v], rest_[3 * v + 1], rest_[3 * v + 2]);
    point_weights(rig.weights.rotation, deform_frame.weight_probes, x, rig.weights.envelope, scratch, weights);
    values[v] = static_cast<float>(weights[probe]);
  }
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
