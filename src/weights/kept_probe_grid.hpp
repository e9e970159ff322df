#pragma once
// The probe grid of the last call, kept while the spheres it was built over stay the same.
// A rig's weight spheres are its probes' rest centres and radii (deform_frame.cpp), which
// most rigs never key: every frame of a sequence, and every batch of points of a frame (the
// CLI deforms a million at a time), then asks for the same grid. At 10,000 probes the
// build took 1.6-1.8 ms (bench_simd_deform reach/.../probes:10000, perf: 4-5% of a call at
// 1M points); the comparison is one pass over the probes.
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "weights/probe_grid.hpp"

namespace probedeform {

class KeptProbeGrid {
 public:
  KeptProbeGrid() = default;
  KeptProbeGrid(const KeptProbeGrid&) {}  // a copy starts empty
  KeptProbeGrid& operator=(const KeptProbeGrid&) { return *this; }

  // ProbeGrid(probes, reach_factor, cell_per_reach): the kept grid where every centre and
  // radius, the factor and the cell size are the last build's, bit for bit; otherwise a
  // new one, kept in its place. Thread-safe; the grid is shared, never changed.
  std::shared_ptr<const ProbeGrid> grid(std::span<const WeightProbe> probes, double reach_factor,
                                        double cell_per_reach = kCellPerReach);

 private:
  struct Sphere {
    Vec3 centre;
    double radius;
    bool operator==(const Sphere&) const = default;
  };
  std::mutex mutex_;
  std::vector<Sphere> spheres_;
  double reach_factor_ = 0.0;
  double cell_per_reach_ = 0.0;
  std::shared_ptr<const ProbeGrid> grid_;
};

}  // namespace probedeform
