#pragma once
// The probe grid as the shader reads it (many probes): where a frame's weights reach
// a bounded distance (cutoff and curve falloffs, weights/probe_grid.hpp's reach_factor), the
// host builds a ProbeGrid over the probes' spheres once per frame and writes it into each
// chunk's frame buffer after the curves (shaders/deform_layout.h, kGrid*); the pipeline with
// kSpecProbeGrid then visits only the candidates of each point's cell.
//
// The grid is built in world coordinates, in double; each chunk gets the grid's origin
// relative to its own origin o (in double, then rounded to float), the same as its points,
// so a cloud far from the world origin finds its cells to float precision of its extent.
// ProbeGrid grows every sphere by a pad meant for float32 cell rounding, so a point the
// shader puts in a neighbouring cell still finds every probe that reaches it.
#include <cstddef>
#include <memory>
#include <span>

#include "deform/deform_frame.hpp"
#include "math/types.hpp"
#include "weights/kept_probe_grid.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform::gpu {

// The fewest probes for which the grid is taken: one more than deform_layout.h's
// kMaxUnrolledProbes (checked in the .cpp; that header is the library's private one). Up to
// there the passes are straight-line code, which on llvmpipe costs about a tenth a probe of
// any loop's (reads go lane by lane in loops), the grid's loop included; beyond it both are
// loops, and the grid's visits a subset of the probes for one more read a trip (measured at
// 10,648 probes, 7.6 in reach of 35 candidates: 116-309x the plain loop's points/s; a rig
// whose every probe reaches every point would pay that read for nothing).
inline constexpr std::size_t kGridMinProbes = 33;

// Whether deform_points reads a probe grid for `frame`: bounded reach (reach_factor of its
// weights) and at least kGridMinProbes probes.
bool takes_probe_grid(const DeformFrame& frame);

// The grid over `frame`'s weight probes and their reach, where takes_probe_grid(frame)
// (else null): `kept`'s, where the spheres are the last call's.
std::shared_ptr<const ProbeGrid> make_probe_grid(const DeformFrame& frame, KeptProbeGrid& kept);

// Floats of the grid in the frame buffer: header, cell starts, indices.
std::size_t probe_grid_floats(const ProbeGrid& grid);

// Writes `grid` for a chunk with origin `origin` into `out` (probe_grid_floats(grid) floats),
// laid out as deform_layout.h's kGrid* say.
void write_probe_grid(const ProbeGrid& grid, const Vec3& origin, std::span<float> out);
// The header alone (origin, cell size, dims, where the lists start): what differs between
// two chunks' copies of one grid, so a buffer that holds `grid` already needs only this.
void write_probe_grid_header(const ProbeGrid& grid, const Vec3& origin, std::span<float> out);

}  // namespace probedeform::gpu
