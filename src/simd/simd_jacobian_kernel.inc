// J and R_J of a block's points, for the attribute rules (math.md "Attributes carried by a
// point"): the blend's own float maps, widened to the double rows that PointBuffers'
// linear_maps and rotations take. For the lie blend R_J is exp([ω̄]x) itself (math.md: no
// decomposition), the rotation that blend_slice computes on the way to J = exp([ω̄]x)
// exp(Ȳ); Maps keeps it beside J.
//
// Included by simd_kernel.inc after Maps and BlockInput, inside its anonymous namespace, so
// that it compiles once per instruction set with the kernel's flags.

// Lane l's J and R_J into linear[0 .. 8] and rotation[0 .. 8], row by row; a lane the
// kernel leaves alone (BlockInput::special) gets the identity's, so that whatever follows its
// point stays too (its far points are then redone in double by finish_float_deform).
PD_INLINE void store_lane_maps(const Maps& maps, const BlockInput& in, std::size_t l, double* linear,
                               double* rotation) {
  const bool alone = (in.special >> l & 1u) != 0;
  for (std::size_t k = 0; k < 9; ++k) {
    const double identity = k % 4 == 0 ? 1.0 : 0.0;
    linear[k] = alone ? identity : static_cast<double>(maps.j[k][l]);
    rotation[k] = alone ? identity : static_cast<double>(maps.r[k][l]);
  }
}

// Points 0 .. count - 1 of a block whose maps lie one after another (9 doubles a point).
PD_INLINE void store_block_maps(const Maps& maps, const BlockInput& in, std::size_t count, double* linear,
                                double* rotations) {
  for (std::size_t l = 0; l < count; ++l) store_lane_maps(maps, in, l, linear + 9 * l, rotations + 9 * l);
}

// Points 0 .. count - 1 of a block into float columns, component k of point l at
// columns[k * stride + l] (J's nine row by row, then R_J's): the values store_lane_maps
// widens, the same identity for a lane left alone.
PD_INLINE void store_block_float_maps(const Maps& maps, const BlockInput& in, std::size_t count, float* columns,
                                      std::size_t stride) {
  for (std::size_t k = 0; k < 9; ++k) {
    const float identity = k % 4 == 0 ? 1.0f : 0.0f;
    float* linear = columns + k * stride;
    float* rotation = columns + (9 + k) * stride;
    for (std::size_t l = 0; l < count; ++l) {
      const bool alone = (in.special >> l & 1u) != 0;
      linear[l] = alone ? identity : maps.j[k][l];
      rotation[l] = alone ? identity : maps.r[k][l];
    }
  }
}

// The grid path's: point l's maps at its index, indices[l].
PD_INLINE void scatter_block_maps(const Maps& maps, const BlockInput& in, const std::uint32_t* indices,
                                  std::size_t count, double* linear, double* rotations) {
  for (std::size_t l = 0; l < count; ++l) {
    const std::size_t i = 9 * static_cast<std::size_t>(indices[l]);
    store_lane_maps(maps, in, l, linear + i, rotations + i);
  }
}
