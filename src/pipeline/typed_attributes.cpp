#include "pipeline/typed_attributes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <utility>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "deform/non_finite_point.hpp"
#include "deform/point_isolation.hpp"
#include "io/column.hpp"
#include "io/ply.hpp"
#include "math/splat_block.hpp"

namespace probedeform {

namespace {

// Points whose J and R_J one call of the reference gives, at least: a piece's maps (21 doubles
// a point: 344 kB) stay in L2 for the rules that follow, and a batch of 1M points is 512
// tasks to share between the cores. The reference's set-up (the probes' grid and kernel)
// is paid once a piece, so a rig of many probes takes pieces of kPointsPerProbe points a
// probe (200k splats, 10,000 probes: 0.44 s in pieces of 2048 points, 0.18 s in 81,920).
constexpr std::size_t kPiecePoints = 2048;
constexpr std::size_t kPointsPerProbe = 8;
// Points whose scalars are gathered from their columns at a time (a planned attribute's a
// point after another, a splat's a block of lanes at a time), deformed and stored back.
constexpr std::size_t kTilePoints = 64;
// Scalars of a row between two prefetches of the next splat block's rows: 8 floats are 32
// bytes, so every cache line of a row is asked for.
constexpr std::size_t kPrefetchStep = 8;

// The lists of scalar names TypedBatch holds, in its order.
std::vector<const std::vector<std::string>*> component_lists(const AttributePlan& plan) {
  std::vector<const std::vector<std::string>*> lists;
  for (const TypedAttribute& a : plan.attributes) lists.push_back(&a.components);
  if (plan.splats) {
    lists.push_back(&plan.splats->scale);
    lists.push_back(&plan.splats->rot);
    lists.push_back(&plan.splats->f_rest);
  }
  if (!plan.jacobian.empty()) lists.push_back(&plan.jacobian);
  return lists;
}

Mat3 rows_at(const double* rows) {
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = rows[3 * r + c];
  }
  return m;
}

Vec3 vec3_at(std::span<const double> xyz, std::size_t i) { return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}; }

// `value` rounded to float as a float column rounds it (io::convert_from_double): the
// common case inline, values beyond float's range by the column's own rule.
float to_float(double value) {
  constexpr double kLargest = std::numeric_limits<float>::max();
  if (!(std::fabs(value) > kLargest)) return static_cast<float>(value);  // NaN included
  return io::convert_from_double<float>(value);
}

}  // namespace

template <class T>
void TypedBatch::Scalar::load(std::size_t from, std::size_t m, T* to, std::size_t step) const {
  if (floats != nullptr) {
    for (std::size_t t = 0; t < m; ++t) to[step * t] = floats[(from + t) * stride];
  } else {
    for (std::size_t t = 0; t < m; ++t) to[step * t] = static_cast<T>(doubles[(from + t) * stride]);
  }
}

template <class T>
void TypedBatch::Scalar::store(std::size_t from, std::size_t m, const T* values, std::size_t step) const {
  if (floats != nullptr && std::is_same_v<T, float>) {
    for (std::size_t t = 0; t < m; ++t) floats[(from + t) * stride] = static_cast<float>(values[step * t]);
  } else if (floats != nullptr) {
    for (std::size_t t = 0; t < m; ++t) floats[(from + t) * stride] = to_float(values[step * t]);
  } else {
    for (std::size_t t = 0; t < m; ++t) doubles[(from + t) * stride] = values[step * t];
  }
}

bool TypedBatch::bind_in_place(io::PlyElement* vertex, const std::string& name, std::size_t begin, Scalar& scalar) {
  scalar.floats = nullptr;
  scalar.doubles = nullptr;
  scalar.stride = 1;
  scalar.in_rows = false;
  io::PlyProperty* property = vertex == nullptr ? nullptr : vertex->find(name);
  if (property == nullptr || property->is_list()) return false;
  // Where the values lie: in the file's rows as read, or in the property's column.
  const auto bind = [&](auto*& first, auto view) {
    if (view.first == nullptr) return;
    first = view.first + begin * view.stride;
    scalar.stride = view.stride;
    scalar.in_rows = property->in_rows();
    scalar.row_offset = property->row_offset();
  };
  if (property->type() == io::ScalarType::Float32) bind(scalar.floats, property->in_place<float>());
  if (property->type() == io::ScalarType::Float64) bind(scalar.doubles, property->in_place<double>());
  return scalar.floats != nullptr || scalar.doubles != nullptr;
}

bool TypedBatch::bind_triple(io::PointFile& file, const std::array<std::string, 3>& names, std::vector<Scalar>& to) {
  to.assign(3, Scalar{});
  auto* ply = dynamic_cast<io::PlyFile*>(&file);
  io::PlyElement* vertex = ply == nullptr ? nullptr : ply->find_element("vertex");
  for (std::size_t a = 0; a < 3; ++a) {
    if (!bind_in_place(vertex, names[a], begin_, to[a])) {
      to.clear();
      return false;
    }
  }
  return true;
}

void TypedBatch::read(io::PointFile& file, const AttributePlan& plan, std::size_t begin, std::size_t count,
                      bool in_place) {
  begin_ = begin;
  count_ = count;
  positions_.clear();
  normals_.clear();
  const auto lists = component_lists(plan);
  list_starts_.assign(1, 0);
  for (const auto* names : lists) list_starts_.push_back(list_starts_.back() + names->size());
  scalars_.resize(list_starts_.back());
  io::PlyElement* vertex = nullptr;
  if (auto* ply = dynamic_cast<io::PlyFile*>(&file); ply != nullptr && in_place) vertex = ply->find_element("vertex");
  std::size_t s = 0;
  for (std::size_t l = 0; l < lists.size(); ++l) {
    // --write-jacobian's J is only written.
    const bool written_only = !plan.jacobian.empty() && l + 1 == lists.size();
    for (const std::string& name : *lists[l]) {
      Scalar& scalar = scalars_[s++];
      if (bind_in_place(vertex, name, begin, scalar)) {
        scalar.buffer = {};
        continue;
      }
      scalar.buffer.resize(count);
      if (!written_only) file.read_scalar_range(name, begin, scalar.buffer);
      scalar.doubles = scalar.buffer.data();
    }
  }
  splat_rows_ = {};
  if (!plan.splats) return;
  // The splats' scalars in one set of rows, all floats at a whole float's offset.
  const std::size_t first = list_starts_[plan.attributes.size()], last = list_starts_[plan.attributes.size() + 3];
  const Scalar& lead = scalars_[first];
  if (lead.floats == nullptr || !lead.in_rows || lead.row_offset % sizeof(float) != 0) return;
  std::vector<std::size_t> offsets;
  std::size_t low = lead.stride, high = 0;
  for (std::size_t c = first; c < last; ++c) {
    const Scalar& scalar = scalars_[c];
    const std::size_t at = scalar.row_offset / sizeof(float);
    if (scalar.floats == nullptr || !scalar.in_rows || scalar.stride != lead.stride ||
        scalar.row_offset % sizeof(float) != 0 || at >= lead.stride ||
        scalar.floats != lead.floats - lead.row_offset / sizeof(float) + at)
      return;
    offsets.push_back(at);
    low = std::min(low, at);
    high = std::max(high, at + 1);
  }
  const std::size_t window = (high - low + kSplatRowTile - 1) / kSplatRowTile * kSplatRowTile;
  if (window > SplatRows::kMaxWindow || window > lead.stride) return;
  splat_rows_ = {lead.floats - lead.row_offset / sizeof(float), lead.stride, std::min(low, lead.stride - window),
                 window, std::move(offsets)};
}

void TypedBatch::deform_range(const AttributePlan& plan, std::size_t first, std::size_t n, std::span<const double> rest,
                              std::span<const double> deformed, const double* maps, const double* rotations,
                              bool float_rules) {
  const std::vector<TypedAttribute>& typed = plan.attributes;
  const std::size_t lists = list_starts_.size() - 1;
  const bool jacobian = !plan.jacobian.empty();
  // The splats in float where asked and every one of their scalars is a float column (a
  // double one keeps its bits where the block leaves a lane alone only through doubles).
  bool float_splats = float_rules && plan.splats.has_value();
  for (std::size_t s = typed.size(); float_splats && s < typed.size() + 3; ++s) {
    for (std::size_t c = list_starts_[s]; c < list_starts_[s + 1]; ++c)
      float_splats = float_splats && scalars_[c].floats != nullptr;
  }
  // The tile of the planned attributes and J: list l's scalars of point t at
  // tile[kTilePoints * list_starts_[l] + k t + c]. The splats' go through a SplatBlock.
  thread_local std::vector<double> tile;
  tile.resize(kTilePoints * scalars_.size());
  const auto list_tile = [&](std::size_t l) { return tile.data() + kTilePoints * list_starts_[l]; };
  const auto width = [&](std::size_t l) { return list_starts_[l + 1] - list_starts_[l]; };
  const auto in_tile = [&](std::size_t l) { return l < typed.size() || (jacobian && l + 1 == lists); };
  for (std::size_t t0 = 0; t0 < n; t0 += kTilePoints) {
    const std::size_t m = std::min(kTilePoints, n - t0);
    const std::size_t base = first + t0;  // in the batch
    for (std::size_t l = 0; l < typed.size(); ++l) {
      const std::size_t k = width(l);
      for (std::size_t c = 0; c < k; ++c) scalars_[list_starts_[l] + c].load(base, m, list_tile(l) + c, k);
    }
    for (std::size_t t = 0; t < m && (jacobian || !typed.empty()); ++t) {
      const std::size_t i = base + t;
      const double* j = maps + 9 * (t0 + t);
      const Vec3 x = vec3_at(rest, i);
      if (!x.allFinite()) {
        // Left unchanged, as the backends leave its position: its map is the identity.
        if (jacobian) {
          double* out = list_tile(lists - 1) + 9 * t;
          for (std::size_t k = 0; k < 9; ++k) out[k] = k % 4 == 0 ? 1.0 : 0.0;
        }
        continue;
      }
      if (jacobian) std::copy_n(j, 9, list_tile(lists - 1) + 9 * t);
      if (typed.empty()) continue;
      AttributeFrame at;
      at.map.linear = rows_at(j);
      at.map.offset = vec3_at(deformed, i) - at.map.linear * x;
      at.rotation = rows_at(rotations + 9 * (t0 + t));
      for (std::size_t a = 0; a < typed.size(); ++a) {
        const std::size_t k = width(a);
        deform_attribute(typed[a].type, at, std::span(list_tile(a) + k * t, k));
      }
    }
    for (std::size_t l = 0; l < lists; ++l) {
      if (!in_tile(l)) continue;
      const std::size_t k = width(l);
      for (std::size_t c = 0; c < k; ++c) scalars_[list_starts_[l] + c].store(base, m, list_tile(l) + c, k);
    }
    if (!plan.splats) continue;
    // The splats, a block of lanes at a time; a point left unchanged (and a lane past the
    // last point) takes the identity, which gives its values back bit for bit.
    if (float_splats) {
      SplatBlockFloat block;
      for (std::size_t b0 = 0; b0 < m; b0 += kSplatFloatLanes) {
        deform_splats(plan, block, maps + 9 * (t0 + b0), rotations + 9 * (t0 + b0), rest, base + b0,
                      std::min(kSplatFloatLanes, m - b0));
      }
    } else {
      SplatBlock block;
      for (std::size_t b0 = 0; b0 < m; b0 += kSplatLanes) {
        deform_splats(plan, block, maps + 9 * (t0 + b0), rotations + 9 * (t0 + b0), rest, base + b0,
                      std::min(kSplatLanes, m - b0));
      }
    }
  }
}

template <class Block>
void TypedBatch::deform_splats(const AttributePlan& plan, Block& block, const double* maps, const double* rotations,
                               std::span<const double> rest, std::size_t from, std::size_t lanes) {
  using Number = typename Block::Lanes::value_type;
  constexpr std::size_t kLanes = std::tuple_size_v<typename Block::Lanes>;
  for (std::size_t l = 0; l < kLanes; ++l) {
    const bool moved = l < lanes && vec3_at(rest, from + l).allFinite();
    for (std::size_t k = 0; k < 9; ++k) {
      block.linear[k][l] = moved ? static_cast<Number>(maps[9 * l + k]) : Number(k % 4 == 0 ? 1 : 0);
      block.rotation[k][l] = moved ? static_cast<Number>(rotations[9 * l + k]) : Number(k % 4 == 0 ? 1 : 0);
    }
  }
  deform_splat_values(plan, block, from, lanes, false);
}

template <class Block>
void TypedBatch::deform_splat_values(const AttributePlan& plan, Block& block, std::size_t from, std::size_t lanes,
                                     bool by_rows) {
  by_rows = by_rows && std::is_same_v<typename Block::Lanes::value_type, float>;
  constexpr std::size_t kLanes = std::tuple_size_v<typename Block::Lanes>;
  const std::size_t splat_list = plan.attributes.size();  // scale, then rot, then f_rest
  const std::size_t rest_count = plan.splats->f_rest.size();
  const Scalar* scale = &scalars_[list_starts_[splat_list]];
  const Scalar* rot = &scalars_[list_starts_[splat_list + 1]];
  const Scalar* f_rest = &scalars_[list_starts_[splat_list + 2]];
  // The block's lanes of each splat scalar, in scalars_' order.
  std::array<typename Block::Lanes*, 52> values{};
  for (std::size_t k = 0; k < 3; ++k) values[k] = &block.log_scale[k];
  for (std::size_t k = 0; k < 4; ++k) values[3 + k] = &block.rot[k];
  for (std::size_t c = 0; c < rest_count; ++c) values[7 + c] = &block.f_rest[c];
  const std::size_t value_count = 7 + rest_count;
  // With `by_rows`, the rows' window transposed into a tile and the values taken from it;
  // the tile keeps the window's other scalars for the way back, which writes their bits as
  // they were read.
  alignas(64) float tile[SplatRows::kMaxWindow * kSplatFloatLanes];
  float* const rows = splat_rows_.base + from * splat_rows_.stride + splat_rows_.window_start;
  const auto in_tile = [&](std::size_t c) {
    return tile + (splat_rows_.offsets[c] - splat_rows_.window_start) * kSplatFloatLanes;
  };
  if (by_rows) {
    splat_rows_to_tile(rows, splat_rows_.stride, lanes, splat_rows_.window, tile);
    for (std::size_t c = 0; c < value_count; ++c) std::memcpy(values[c]->data(), in_tile(c), sizeof(*values[c]));
  } else {
    for (std::size_t k = 0; k < 3; ++k) scale[k].load(from, lanes, block.log_scale[k].data(), 1);
    for (std::size_t k = 0; k < 4; ++k) rot[k].load(from, lanes, block.rot[k].data(), 1);
    for (std::size_t c = 0; c < rest_count; ++c) f_rest[c].load(from, lanes, block.f_rest[c].data(), 1);
  }
  for (std::size_t l = lanes; l < kLanes; ++l) {
    for (auto& scale_lanes : block.log_scale) scale_lanes[l] = 0;
    for (std::size_t k = 0; k < 4; ++k) block.rot[k][l] = k == 0 ? 1 : 0;
    for (std::size_t c = 0; c < rest_count; ++c) block.f_rest[c][l] = 0;
  }
  // The values of the block after the next on their way from memory while this one is
  // deformed (one block ahead came too late): in a PLY's rows (a splat file's 62 floats a
  // splat, 4 or 5 cache lines) every 8th of them touches each line of a row; columns the
  // hardware's prefetcher follows by itself, and so it does rows read a row at a time (by_rows:
  // the same time without these prefetches, which then stalled on their own).
  const Scalar* const splat_scalars = scale;
  const std::size_t splat_count = list_starts_[splat_list + 3] - list_starts_[splat_list];
  if (!by_rows && splat_scalars[0].stride > 1) {
    for (std::size_t i = from + 2 * kLanes; i < std::min(from + 3 * kLanes, count_); ++i) {
      for (std::size_t c = 0; c < splat_count; c += kPrefetchStep) {
        const Scalar& scalar = splat_scalars[c];
        if (scalar.floats != nullptr) __builtin_prefetch(scalar.floats + i * scalar.stride, 1);
      }
      const Scalar& last = splat_scalars[splat_count - 1];
      if (last.floats != nullptr) __builtin_prefetch(last.floats + i * last.stride, 1);
    }
  }
  deform_splat_block(block, plan.splats->degree);
  if (by_rows) {
    for (std::size_t c = 0; c < value_count; ++c) std::memcpy(in_tile(c), values[c]->data(), sizeof(*values[c]));
    splat_tile_to_rows(tile, lanes, splat_rows_.window, rows, splat_rows_.stride);
    return;
  }
  for (std::size_t k = 0; k < 3; ++k) scale[k].store(from, lanes, block.log_scale[k].data(), 1);
  for (std::size_t k = 0; k < 4; ++k) rot[k].store(from, lanes, block.rot[k].data(), 1);
  for (std::size_t c = 0; c < rest_count; ++c) f_rest[c].store(from, lanes, block.f_rest[c].data(), 1);
}

bool TypedBatch::float_splats_only(const AttributePlan& plan) const {
  if (!plan.splats || !plan.attributes.empty() || !plan.jacobian.empty()) return false;
  for (std::size_t c = list_starts_[0]; c < list_starts_[3]; ++c) {
    if (scalars_[c].floats == nullptr) return false;
  }
  return true;
}

void TypedBatch::deform_float_splats(const AttributePlan& plan, std::size_t first, std::size_t n, const float* columns,
                                     std::size_t stride) {
  SplatBlockFloat block;
  for (std::size_t b0 = 0; b0 < n; b0 += kSplatFloatLanes) {
    const std::size_t lanes = std::min(kSplatFloatLanes, n - b0);
    // A point left unchanged has the identity's maps already (the kernel's, as
    // PointBuffers::float_maps says), and a lane past the last point takes it: both give
    // their values back bit for bit.
    for (std::size_t k = 0; k < 18; ++k) {
      float* to = k < 9 ? block.linear[k].data() : block.rotation[k - 9].data();
      std::memcpy(to, columns + k * stride + b0, lanes * sizeof(float));
      std::fill(to + lanes, to + kSplatFloatLanes, k % 9 % 4 == 0 ? 1.0F : 0.0F);
    }
    deform_splat_values(plan, block, first + b0, lanes, splat_rows_.base != nullptr);
  }
}

void TypedBatch::deform(const AttributePlan& plan, std::span<const double> rest, std::span<const double> deformed,
                        std::span<const double> linear_maps, std::span<const double> rotations) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count_, kPiecePoints),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      deform_range(plan, range.begin(), range.size(), rest, deformed,
                                   linear_maps.data() + 9 * range.begin(), rotations.data() + 9 * range.begin(), false);
                    });
}

namespace {

// Rows ahead of the one loaded whose cache lines load_triples asks for. Its walk is the first
// touch of a piece's rows in the one pass, and the splat rules read the rest of each row
// right after: without the prefetch each row's lines were misses waited on, by the load and
// again by the rules' tiles (3M splats, deform stage 0.157-0.166 -> 0.143-0.148 s; 8 or 32
// rows ahead no better).
constexpr std::size_t kRowsAhead = 16;

// A thread's buffers for its pieces' kernel calls.
struct PieceScratch {
  std::vector<double> rest, positions, normals, linear, rotations;
  std::vector<float> columns;
};

}  // namespace

void TypedBatch::load_triples(const std::vector<Scalar>& xyz, std::size_t first, std::size_t n, double* to,
                              bool prefetch) const {
  const Scalar& lead = xyz[0];
  // A row's width from the first value, in floats (a cache line every 16).
  const std::size_t row_floats = lead.floats != nullptr ? lead.stride : 2 * lead.stride;
  const auto* base = lead.floats != nullptr ? static_cast<const void*>(lead.floats) : lead.doubles;
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t ahead = first + t + kRowsAhead;
    if (prefetch && ahead < count_ && lead.in_rows) {
      const float* row = static_cast<const float*>(base) + ahead * row_floats;
      for (std::size_t f = 0; f < row_floats; f += 16) __builtin_prefetch(row + f, 1);
    }
    for (std::size_t a = 0; a < 3; ++a) to[3 * t + a] = xyz[a].at(first + t);
  }
}

template <class Piece>
void TypedBatch::in_pieces(const DeformFrame& frame, const Piece& piece) {
  const std::size_t size =
      (std::max(kPiecePoints, kPointsPerProbe * frame.probes.size()) + kPiecePoints - 1) / kPiecePoints * kPiecePoints;
  const std::size_t pieces = (count_ + size - 1) / size;
  // Each piece's error, so that the lowest point's is the one thrown whatever the schedule.
  std::vector<std::exception_ptr> errors(pieces);
  tbb::parallel_for(std::size_t{0}, pieces, [&](std::size_t p) {
    const std::size_t first = p * size, n = std::min(size, count_ - first);
    // Isolated: while the reference waits on its own tasks, this thread runs no other piece,
    // which would take the same scratch.
    tbb::this_task_arena::isolate([&] {
      try {
        piece(first, n);
      } catch (const NonFinitePointError& error) {
        errors[p] = std::make_exception_ptr(error.offset_by(first));
      }
    });
  });
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

void TypedBatch::deform(const AttributePlan& plan, const DeformFrame& frame, std::span<const double> rest,
                        std::span<const double> mask, std::span<const double> deformed, const simd::SimdDeformer* simd,
                        bool float_columns) {
  tbb::enumerable_thread_specific<PieceScratch> scratch;
  // The splats' rules in float where the simd backend's float kernel gave J and R_J; with
  // nothing but splats, J and R_J as its float columns.
  const bool float_rules = simd != nullptr && simd::SimdDeformer::blends(frame.blend);
  float_columns = float_columns && float_rules && float_splats_only(plan);
  in_pieces(frame, [&](std::size_t first, std::size_t n) {
    PieceScratch& maps = scratch.local();
    maps.positions.resize(3 * n);
    maps.linear.resize(float_columns ? 0 : 9 * n);
    maps.rotations.resize(float_columns ? 0 : 9 * n);
    maps.columns.resize(float_columns ? 18 * n : 0);
    // Isolated as the positions are: a point left unchanged gets the identity's J and R_J.
    const PointBuffers points{rest.subspan(3 * first, 3 * n),
                              maps.positions,
                              mask.empty() ? mask : mask.subspan(first, n),
                              {},
                              {},
                              maps.linear,
                              maps.rotations,
                              maps.columns};
    (void)(simd != nullptr ? simd->deform_points(frame, points) : deform_isolated(frame, points));
    if (float_columns) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kPiecePoints),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          deform_float_splats(plan, first + r.begin(), r.size(), maps.columns.data() + r.begin(), n);
                        });
      return;
    }
    // The rules of a large piece on every core too.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, kPiecePoints), [&](const tbb::blocked_range<std::size_t>& r) {
          deform_range(plan, first + r.begin(), r.size(), rest, deformed, maps.linear.data() + 9 * r.begin(),
                       maps.rotations.data() + 9 * r.begin(), float_rules);
        });
  });
}

IsolatedPoints TypedBatch::deform_one_pass(const AttributePlan& plan, const DeformFrame& frame,
                                           std::span<double> positions, std::span<const double> mask,
                                           const std::vector<std::span<double>>& vectors,
                                           const std::vector<std::span<double>>& normals,
                                           const simd::SimdDeformer& simd) {
  tbb::enumerable_thread_specific<PieceScratch> scratch;
  tbb::enumerable_thread_specific<IsolatedPoints> isolated;  // each thread's pieces', added up after
  in_pieces(frame, [&](std::size_t first, std::size_t n) {
    PieceScratch& maps = scratch.local();
    // The piece's rest positions copied: the kernel writes the deformed ones over them, and
    // its output may not alias its input. A piece's copy stays in cache, where a copy of
    // the whole batch's was another pass over fresh memory. Bound positions and normals
    // are loaded from the file's values and stored back, the positions through the piece's
    // own output buffer.
    const bool bound = !positions_.empty();
    if (bound) {
      maps.rest.resize(3 * n);
      maps.positions.resize(3 * n);
      load_triples(positions_, first, n, maps.rest.data(), true);
    } else {
      maps.rest.assign(positions.begin() + static_cast<std::ptrdiff_t>(3 * first),
                       positions.begin() + static_cast<std::ptrdiff_t>(3 * (first + n)));
    }
    maps.columns.resize(18 * n);
    PointBuffers points{maps.rest,
                        bound ? std::span<double>(maps.positions) : positions.subspan(3 * first, 3 * n),
                        mask.empty() ? mask : mask.subspan(first, n),
                        {},
                        {},
                        {},
                        {},
                        maps.columns};
    for (const std::span<double>& v : vectors) points.vectors.push_back(v.subspan(3 * first, 3 * n));
    for (const std::span<double>& v : normals) points.normals.push_back(v.subspan(3 * first, 3 * n));
    if (!normals_.empty()) {
      maps.normals.resize(3 * n);
      load_triples(normals_, first, n, maps.normals.data(), !bound);
      points.normals.emplace_back(maps.normals);
    }
    isolated.local() += simd.deform_points(frame, points);
    for (std::size_t a = 0; a < normals_.size(); ++a) normals_[a].store(first, n, maps.normals.data() + a, 3);
    for (std::size_t a = 0; a < positions_.size(); ++a) positions_[a].store(first, n, maps.positions.data() + a, 3);
    // The rules right after, while the piece's maps and rows are in cache.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kPiecePoints),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        deform_float_splats(plan, first + r.begin(), r.size(), maps.columns.data() + r.begin(), n);
                      });
  });
  IsolatedPoints total;
  for (const IsolatedPoints& counts : isolated) total += counts;
  return total;
}

void TypedBatch::write(io::PointFile& file, const AttributePlan& plan) const {
  const auto lists = component_lists(plan);
  std::size_t s = 0;
  for (const auto* names : lists) {
    for (const std::string& name : *names) {
      const Scalar& scalar = scalars_[s++];
      if (!scalar.buffer.empty()) file.write_scalar_range(name, begin_, scalar.buffer);
    }
  }
}

void TypedBatch::compare(const AttributePlan& plan, const TypedBatch& reference, AttributeCheck& check) const {
  if (reference.count_ != count_ || reference.scalars_.size() != scalars_.size()) {
    throw std::logic_error("TypedBatch::compare: the reference holds other points or attributes");
  }
  const auto range_name = [](const std::vector<std::string>& names) {
    return names.size() == 1 ? names.front() : names.front() + ".." + names.back();
  };
  // Lists [first, last) of scalars_, each point's values side by side.
  struct Measured {
    std::size_t attribute, first, last;
  };
  std::vector<Measured> measured;
  const auto list = [&](std::size_t l) { return std::pair(list_starts_[l], list_starts_[l + 1]); };
  for (std::size_t a = 0; a < plan.attributes.size(); ++a) {
    const TypedAttribute& typed = plan.attributes[a];
    const bool quaternion = typed.type == AttributeType::QuaternionXyzw || typed.type == AttributeType::QuaternionWxyz;
    const auto [first, last] = list(a);
    measured.push_back(
        {check.attribute(typed.name, quaternion ? CheckMeasure::Angle : CheckMeasure::Magnitude), first, last});
  }
  std::size_t l = plan.attributes.size();
  if (plan.splats) {
    const std::size_t first = list(l).first, last = list(l + 1).second;  // scale, then rot
    measured.push_back({check.attribute(range_name(plan.splats->scale) + " " + range_name(plan.splats->rot) +
                                            " (the splat's covariance)",
                                        CheckMeasure::Covariance),
                        first, last});
    if (!plan.splats->f_rest.empty()) {
      const auto [f_first, f_last] = list(l + 2);
      measured.push_back(
          {check.attribute(range_name(plan.splats->f_rest) + " (spherical harmonics)", CheckMeasure::Magnitude),
           f_first, f_last});
    }
    l += 3;
  }
  if (!plan.jacobian.empty()) {
    const auto [first, last] = list(l);
    measured.push_back(
        {check.attribute(range_name(plan.jacobian) + " (--write-jacobian)", CheckMeasure::Magnitude), first, last});
  }
  std::vector<double> ours, theirs;
  for (const Measured& m : measured) {
    ours.resize(m.last - m.first);
    theirs.resize(m.last - m.first);
    for (std::size_t t = 0; t < count_; ++t) {
      for (std::size_t s = m.first; s < m.last; ++s) {
        ours[s - m.first] = scalars_[s].at(t);
        theirs[s - m.first] = reference.scalars_[s].at(t);
      }
      check.add(m.attribute, begin_ + t, ours, theirs);
    }
  }
}

}  // namespace probedeform
