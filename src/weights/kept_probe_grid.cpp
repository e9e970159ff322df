#include "weights/kept_probe_grid.hpp"

#include <algorithm>

namespace probedeform {

std::shared_ptr<const ProbeGrid> KeptProbeGrid::grid(std::span<const WeightProbe> probes, double reach_factor,
                                                     double cell_per_reach) {
  const std::lock_guard lock(mutex_);
  const bool same = grid_ != nullptr && reach_factor == reach_factor_ && cell_per_reach == cell_per_reach_ &&
                    std::equal(probes.begin(), probes.end(), spheres_.begin(), spheres_.end(),
                               [](const WeightProbe& p, const Sphere& s) {
                                 return Sphere{p.centre, p.radius} == s;
                               });
  if (same) return grid_;
  auto grid = std::make_shared<const ProbeGrid>(probes, reach_factor, cell_per_reach);  // may throw: keeps the old
  spheres_.resize(probes.size());
  std::transform(probes.begin(), probes.end(), spheres_.begin(), [](const WeightProbe& p) {
    return Sphere{p.centre, p.radius};
  });
  reach_factor_ = reach_factor;
  cell_per_reach_ = cell_per_reach;
  grid_ = grid;
  return grid;
}

}  // namespace probedeform
