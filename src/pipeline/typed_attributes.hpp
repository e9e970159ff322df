#pragma once
// One batch's attributes that follow J or R_J per point beyond the backends' vectors and
// normals (pipeline/attribute_plan.hpp): points, quaternions, matrices and Gaussian splats'
// covariances and spherical harmonics. Deformed with each point's J and R_J (from the simd
// backend's float kernel where it blends the frame's mode, lie; else from the
// double-precision reference, whichever backend moved the positions; or the mesh
// deformer's), computed in double and stored in the file's own type; the splats' rules in
// float (math/splat_block.hpp, SplatBlockFloat) where the simd backend's float kernel gave J
// and R_J and every splat column is float; where the plan is splats alone, with J and R_J
// as the kernel's own float columns (no double round trip) and, where the splats' scalars
// lie in one window of the file's rows, each block's rows transposed into the block in
// registers (math/splat_block.hpp splat_rows_to_tile) instead of a strided walk a scalar;
// and there the file deformer hands the batch's positions, vectors and normals to the same
// kernel calls (deform_one_pass): one kernel pass a point.
// A point whose rest position is not finite keeps every value.
//
// A PLY file's float and double values are changed where they lie (its rows as read, or
// its columns); any other scalar (a VDB attribute, an integer column) goes through a
// buffer of doubles, read_scalar_range before and write_scalar_range after. Either way a
// value is rounded to its type once, as write_scalar_range rounds it, so both give the
// same bits.
#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "deform/deform_frame.hpp"
#include "deform/point_isolation.hpp"
#include "io/point_file.hpp"
#include "pipeline/attribute_check.hpp"
#include "pipeline/attribute_plan.hpp"
#include "simd/simd_deformer.hpp"

namespace probedeform {

namespace io {
class PlyElement;
}

class TypedBatch {
 public:
  // Points [begin, begin + count) of `file`, which must outlive the batch: a PLY column is
  // changed in place by deform. With `in_place` false every scalar is copied into a buffer
  // of its own (and write puts it back): --check's reference, which leaves the file alone.
  void read(io::PointFile& file, const AttributePlan& plan, std::size_t begin, std::size_t count, bool in_place = true);
  // With J and R_J given: `rest`, `deformed`: the batch's positions (3N); `linear_maps`,
  // `rotations`: J and R_J of each point (9N each, row by row).
  void deform(const AttributePlan& plan, std::span<const double> rest, std::span<const double> deformed,
              std::span<const double> linear_maps, std::span<const double> rotations);
  // J and R_J of `frame` (with `mask`, N values or empty), piece by piece on every core, each
  // piece's rules right after it: from `simd` (its deform_points, in float32) where given,
  // which blends lie itself and hands other modes to the reference; else from the
  // double-precision reference (deform_isolated). Throws NonFinitePointError, with the
  // point's index in the batch, for the lowest point deformed to a non-finite position.
  // Where the plan is splats alone, every one of their scalars a float and simd blends the
  // mode, the kernel hands J and R_J over as float columns (PointBuffers::float_maps) and each
  // splat's row is read once for all its scalars (with `float_columns` false, through double
  // rows and scalar by scalar as for any other plan: the same bits, which tests compare).
  void deform(const AttributePlan& plan, const DeformFrame& frame, std::span<const double> rest,
              std::span<const double> mask, std::span<const double> deformed, const simd::SimdDeformer* simd = nullptr,
              bool float_columns = true);
  // Whether the plan is splats alone with every scalar of theirs a float (in the file's rows
  // or columns): the plans whose maps the simd kernel can hand over as float columns, and so
  // the plans deform_one_pass takes.
  bool float_splats_only(const AttributePlan& plan) const;
  // After read, in place: the batch's positions or normals `names` where all three lie in the
  // file's float or double columns or rows (a PLY file's, bound as read binds its scalars),
  // for deform_one_pass to read and write a piece at a time. Returns whether it bound them.
  bool bind_positions(io::PointFile& file, const std::array<std::string, 3>& names) {
    return bind_triple(file, names, positions_);
  }
  bool bind_normals(io::PointFile& file, const std::array<std::string, 3>& names) {
    return bind_triple(file, names, normals_);
  }
  // deform's float-column plan (float_splats_only, and `simd` blends the frame's mode) with
  // the batch's positions, vectors and normals deformed in the same kernel calls: one kernel
  // pass a point, where simd.deform_points for the whole batch and then deform (which asks
  // the kernel again for J and R_J) take two. `positions` (3N): the rest positions, deformed
  // in place (empty where bind_positions bound them); `mask` (N or empty), `vectors`,
  // `normals` (3N each, in place) as PointBuffers'; and the positions and normals bound, each
  // piece's loaded before its call and stored after (rounded as write_vec3_range rounds
  // them), while its rows are in cache. The same bits as those two calls (every point's
  // result is its own, whatever the call's other points); returns what the kernel isolated,
  // and throws as deform does.
  IsolatedPoints deform_one_pass(const AttributePlan& plan, const DeformFrame& frame, std::span<double> positions,
                                 std::span<const double> mask, const std::vector<std::span<double>>& vectors,
                                 const std::vector<std::span<double>>& normals, const simd::SimdDeformer& simd);
  // The buffered scalars back into the file (the in-place ones are there already).
  void write(io::PointFile& file, const AttributePlan& plan) const;
  // Every deformed attribute of this batch against `reference` (the same plan and points,
  // deformed by the CPU reference) into `check` (pipeline/attribute_check.hpp), point
  // indices counted in the file: quaternions by angle, a splat's scale and rot by its
  // covariance, the rest (points, vectors, normals, matrices, J, spherical harmonics) by
  // distance relative to the largest magnitude.
  void compare(const AttributePlan& plan, const TypedBatch& reference, AttributeCheck& check) const;

 private:
  // One scalar of the plan: its batch's values, in the file's float or double column or
  // rows (point i at floats[i * stride]), or in `buffer` (the buffered doubles).
  struct Scalar {
    float* floats = nullptr;
    double* doubles = nullptr;
    std::size_t stride = 1;
    std::size_t row_offset = 0;  // in the file's rows: its byte offset in each row
    bool in_rows = false;
    std::vector<double> buffer;
    double at(std::size_t point) const { return floats != nullptr ? floats[point * stride] : doubles[point * stride]; }
    // The values of points [from, from + m) to `to` (a `step` apart) and back from `values`,
    // in double or float (a float column rounds a double as io::convert_from_double does).
    template <class T>
    void load(std::size_t from, std::size_t m, T* to, std::size_t step) const;
    template <class T>
    void store(std::size_t from, std::size_t m, const T* values, std::size_t step) const;
  };
  // The rules for points [first, first + n) of the batch; `maps`, `rotations`: their J and
  // R_J (9n each). With `float_rules`, the splats' in float (SplatBlockFloat) where all their
  // scalars are float columns.
  void deform_range(const AttributePlan& plan, std::size_t first, std::size_t n, std::span<const double> rest,
                    std::span<const double> deformed, const double* maps, const double* rotations, bool float_rules);
  // The splat rules for `lanes` (at most the block's) points from `from` of the batch, through
  // `block` (SplatBlock or SplatBlockFloat); `maps`, `rotations`: their J and R_J.
  template <class Block>
  void deform_splats(const AttributePlan& plan, Block& block, const double* maps, const double* rotations,
                     std::span<const double> rest, std::size_t from, std::size_t lanes);
  // The rest of it, J and R_J in the block: the values loaded (with `by_rows`, from
  // splat_rows_ a row at a time), deformed and stored back.
  template <class Block>
  void deform_splat_values(const AttributePlan& plan, Block& block, std::size_t from, std::size_t lanes, bool by_rows);
  // The pieces of the batch (frame's piece size), `piece(first, n)` for each on every
  // core; the lowest point's NonFinitePointError (index in the batch) is thrown after all.
  template <class Piece>
  void in_pieces(const DeformFrame& frame, const Piece& piece);
  // The splat rules in float for points [first, first + n) of the batch, whose J and R_J are
  // float columns (PointBuffers::float_maps: component k of point first + t at
  // columns[k * stride + t]; the identity's for a point left unchanged).
  void deform_float_splats(const AttributePlan& plan, std::size_t first, std::size_t n, const float* columns,
                           std::size_t stride);

  std::size_t begin_ = 0, count_ = 0;
  // Per planned attribute, then the splats' scale, rot and f_rest, then --write-jacobian's J:
  // the index of its first scalar in scalars_, and one past its last at the end.
  std::vector<std::size_t> list_starts_;
  std::vector<Scalar> scalars_;
  std::vector<Scalar> positions_, normals_;  // bind_positions', bind_normals': x, y, z, or empty
  bool bind_triple(io::PointFile& file, const std::array<std::string, 3>& names, std::vector<Scalar>& to);
  // Points [first, first + n) of bound `xyz` into `to` (3n), a point at a time; with
  // `prefetch`, where they lie in the file's rows, every cache line of the rows kRowsAhead on.
  void load_triples(const std::vector<Scalar>& xyz, std::size_t first, std::size_t n, double* to, bool prefetch) const;
  // `scalar` bound to `name`'s values from point `begin` where they lie in `vertex` (a PLY
  // file's vertex element, or null): a float or double scalar property. Returns whether.
  static bool bind_in_place(io::PlyElement* vertex, const std::string& name, std::size_t begin, Scalar& scalar);
  // Where the splats' scalars (scale, rot, f_rest) all lie in the file's float rows and
  // within one window of kSplatRowTile-rounded width (at most kMaxWindow floats) of each
  // row: the batch's first row (`base`), the rows' stride, the window's first float and
  // width, and each scalar's float in the row, in scalars_' order; base null otherwise.
  struct SplatRows {
    static constexpr std::size_t kMaxWindow = 64;
    float* base = nullptr;
    std::size_t stride = 0, window_start = 0, window = 0;
    std::vector<std::size_t> offsets;
  };
  SplatRows splat_rows_;
};

}  // namespace probedeform
