#include "vdb/rebucket.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <openvdb/points/AttributeArray.h>
#include <openvdb/points/PointDataGrid.h>
#include <tbb/parallel_for.h>

#include "util/error.hpp"
#include "vdb/position_codes.hpp"

namespace probedeform::vdb {

namespace {

using openvdb::Coord;
using openvdb::Index;
using openvdb::points::AttributeArray;
using openvdb::points::AttributeSet;
using openvdb::points::PointDataTree;
using Leaf = PointDataTree::LeafNodeType;

constexpr Index kVoxels = Leaf::SIZE;  // 512

// The attributes stored as one value in every leaf whose codec gives back the same bits
// when a decoded value is encoded again (compact() re-encodes). Arrays with a fixed-point
// or unit-vector codec stay expanded: re-encoding would move their value by a code.
std::vector<std::size_t> exactly_compactable(const std::vector<Leaf*>& leaves) {
  const auto& descriptor = leaves.front()->attributeSet().descriptor();
  std::vector<std::size_t> positions;
  for (std::size_t a = 0; a < descriptor.size(); ++a) {
    const std::string& codec = descriptor.type(a).second;
    if (codec != "null" && codec != "trnc" && codec != "grp" && codec != "str") continue;
    const bool uniform = std::all_of(leaves.begin(), leaves.end(),
                                     [&](const Leaf* leaf) { return leaf->attributeSet().getConst(a)->isUniform(); });
    if (uniform) positions.push_back(a);
  }
  return positions;
}

// The source side of a run of copies into one new leaf: all from one old leaf.
struct Run {
  std::uint32_t source_leaf;
  std::uint64_t begin, end;  // into the pairs
};

// What copyValues walks: (index in the old leaf, index in the new leaf) pairs.
struct CopyPair {
  Index source, target;
};

class PairIterator {
 public:
  PairIterator(const CopyPair* begin, const CopyPair* end) : at_(begin), end_(end) {}
  operator bool() const { return at_ != end_; }
  PairIterator& operator++() {
    ++at_;
    return *this;
  }
  Index sourceIndex() const { return at_->source; }
  Index targetIndex() const { return at_->target; }

 private:
  const CopyPair* at_;
  const CopyPair* end_;
};

}  // namespace

void rebucket_points(PointGridView& view, std::span<const double> xyz, const std::function<void()>& release_xyz) {
  if (view.count == 0) return;
  if (view.count > std::numeric_limits<std::uint32_t>::max()) {
    // OpenVDB indexes a leaf's points with 32 bits; a grid of more is a 64-bit sort away.
    throw UnsupportedError("grid '" + view.grid->getName() + "': more than 2^32 points in one grid");
  }
  const openvdb::math::Transform& transform = view.grid->constTransform();
  const std::vector<Leaf*>& sources = view.leaves;
  const std::vector<openvdb::Index64>& offsets = view.offsets;
  auto first_of = [&](std::size_t l) -> std::uint64_t { return l == 0 ? 0 : offsets[l - 1]; };
  auto voxel_of = [&](std::uint64_t p) {
    return Coord::round(transform.worldToIndex(openvdb::Vec3d(xyz[3 * p], xyz[3 * p + 1], xyz[3 * p + 2])));
  };

  // Replaces attribute `a` of every old leaf by a one-value array, so its memory goes.
  const AttributeSet::Descriptor::Ptr descriptor = sources.front()->attributeSet().descriptorPtr();
  auto release = [&](std::size_t a) {
    const openvdb::NamePair type = descriptor->type(a);
    tbb::parallel_for(std::size_t{0}, sources.size(), [&](std::size_t l) {
      auto set = sources[l]->stealAttributeSet();
      set->replace(a, AttributeArray::create(type, 1));
      sources[l]->replaceAttributeSet(set.release(), /*allowMismatchingDescriptors=*/true);
    });
  };
  const std::size_t position = descriptor->find("P");
  const std::vector<std::size_t> compactable = exactly_compactable(sources);
  release(position);  // the new positions come from `xyz`

  // 1. The new leaves: the distinct origins of the new voxels, sorted.
  std::vector<std::vector<Coord>> origins_by_source(sources.size());
  tbb::parallel_for(std::size_t{0}, sources.size(), [&](std::size_t l) {
    std::vector<Coord>& origins = origins_by_source[l];
    for (std::uint64_t p = first_of(l); p < offsets[l]; ++p) {
      const Coord origin = voxel_of(p) & ~(Leaf::DIM - 1);
      if (std::find(origins.begin(), origins.end(), origin) == origins.end()) origins.push_back(origin);
    }
  });
  std::vector<Coord> origins;
  for (const auto& some : origins_by_source) origins.insert(origins.end(), some.begin(), some.end());
  std::sort(origins.begin(), origins.end());
  origins.erase(std::unique(origins.begin(), origins.end()), origins.end());
  decltype(origins_by_source)().swap(origins_by_source);  // frees it (assigning {} would keep the capacity)

  // 2. Every point's new leaf and voxel (two arrays: 6 bytes a point, not 8).
  std::vector<std::uint32_t> leaf_of(view.count);
  std::vector<std::uint16_t> voxel_in_leaf(view.count);
  tbb::parallel_for(std::size_t{0}, sources.size(), [&](std::size_t l) {
    Coord last_origin(std::numeric_limits<int>::max());
    std::uint32_t last_leaf = 0;
    for (std::uint64_t p = first_of(l); p < offsets[l]; ++p) {
      const Coord voxel = voxel_of(p);
      const Coord origin = voxel & ~(Leaf::DIM - 1);
      if (origin != last_origin) {  // points of a leaf mostly stay together
        last_origin = origin;
        last_leaf = static_cast<std::uint32_t>(std::lower_bound(origins.begin(), origins.end(), origin) - origins.begin());
      }
      leaf_of[p] = last_leaf;
      voxel_in_leaf[p] = static_cast<std::uint16_t>(Leaf::coordToOffset(voxel));
    }
  });

  // 3. Each new leaf's points in voxel order, in their old order within a voxel (a
  // counting sort: by leaf over all points, then by voxel within each leaf).
  std::vector<std::uint64_t> leaf_start(origins.size() + 1, 0);
  for (const std::uint32_t t : leaf_of) ++leaf_start[t + 1];
  for (std::size_t t = 0; t < origins.size(); ++t) leaf_start[t + 1] += leaf_start[t];
  std::vector<std::uint32_t> by_leaf(view.count);  // a grid holds fewer than 2^32 points (checked)
  {
    std::vector<std::uint64_t> next(leaf_start.begin(), leaf_start.end() - 1);
    for (std::uint64_t p = 0; p < view.count; ++p) by_leaf[next[leaf_of[p]]++] = static_cast<std::uint32_t>(p);
  }
  decltype(leaf_of)().swap(leaf_of);
  std::vector<CopyPair> pairs(view.count);
  std::vector<std::vector<Run>> runs(origins.size());
  std::vector<Leaf*> targets(origins.size());
  const AttributeSet& prototype = sources.front()->attributeSet();
  // The registry lock is taken once for every new leaf's arrays, not once per array.
  auto lock = std::make_unique<AttributeArray::ScopedRegistryLock>();
  tbb::parallel_for(std::size_t{0}, origins.size(), [&](std::size_t t) {
    const std::uint64_t begin = leaf_start[t], end = leaf_start[t + 1];
    std::array<Index, kVoxels + 1> voxel_end{};
    for (std::uint64_t k = begin; k < end; ++k) ++voxel_end[voxel_in_leaf[by_leaf[k]] + 1];
    for (Index v = 0; v < kVoxels; ++v) voxel_end[v + 1] += voxel_end[v];
    // Each point's index in the new leaf, and the old leaf it comes from.
    std::vector<std::pair<std::uint32_t, CopyPair>> from(end - begin);
    std::array<Index, kVoxels> next{};
    std::copy(voxel_end.begin(), voxel_end.end() - 1, next.begin());
    for (std::uint64_t k = begin; k < end; ++k) {
      const std::uint64_t p = by_leaf[k];
      const std::uint32_t source = static_cast<std::uint32_t>(std::upper_bound(offsets.begin(), offsets.end(), p) - offsets.begin());
      from[k - begin] = {source, {static_cast<Index>(p - first_of(source)), next[voxel_in_leaf[p]]++}};
    }
    std::stable_sort(from.begin(), from.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 0; i < from.size(); ++i) {
      pairs[begin + i] = from[i].second;
      if (runs[t].empty() || runs[t].back().source_leaf != from[i].first) runs[t].push_back({from[i].first, begin + i, begin + i});
      runs[t].back().end = begin + i + 1;
    }
    auto* leaf = new Leaf(origins[t]);
    std::vector<openvdb::PointDataIndex32> ends(kVoxels);
    for (Index v = 0; v < kVoxels; ++v) ends[v] = openvdb::PointDataIndex32(voxel_end[v + 1]);
    leaf->setOffsets(ends);
    // Arrays of the old leaves' types (sharing their descriptor), one value each until filled.
    leaf->replaceAttributeSet(new AttributeSet(prototype, static_cast<Index>(end - begin), lock.get()),
                              /*allowMismatchingDescriptors=*/true);
    targets[t] = leaf;
  });
  lock.reset();
  decltype(voxel_in_leaf)().swap(voxel_in_leaf);
  decltype(by_leaf)().swap(by_leaf);

  // 4. P, relative to each point's new voxel; then the positions can go.
  const auto code_max = fixed_point_max(descriptor->type(position).second);
  tbb::parallel_for(std::size_t{0}, targets.size(), [&](std::size_t t) {
    Leaf& leaf = *targets[t];
    openvdb::points::AttributeWriteHandle<openvdb::Vec3f> handle(leaf.attributeArray(position));
    for (const Run& run : runs[t]) {
      const std::uint64_t first = first_of(run.source_leaf);
      for (std::uint64_t k = run.begin; k < run.end; ++k) {
        const std::uint64_t p = first + pairs[k].source;
        const openvdb::Vec3d index = transform.worldToIndex(openvdb::Vec3d(xyz[3 * p], xyz[3 * p + 1], xyz[3 * p + 2]));
        const openvdb::Vec3d offset = index - Coord::round(index).asVec3d();
        handle.set(pairs[k].target, openvdb::Vec3f(offset_for_nearest_code(offset[0], code_max),
                                                   offset_for_nearest_code(offset[1], code_max),
                                                   offset_for_nearest_code(offset[2], code_max)));
      }
    }
  });
  if (release_xyz) release_xyz();

  // 5. The other attributes, one at a time; each old array is released once copied.
  for (std::size_t a = 0; a < descriptor->size(); ++a) {
    if (a == position) continue;
    // Delay-loaded arrays are read here, once each, before several new leaves copy from them.
    tbb::parallel_for(std::size_t{0}, sources.size(), [&](std::size_t l) { sources[l]->constAttributeArray(a).loadData(); });
    const bool compact = std::find(compactable.begin(), compactable.end(), a) != compactable.end();
    tbb::parallel_for(std::size_t{0}, targets.size(), [&](std::size_t t) {
      AttributeArray& array = targets[t]->attributeArray(a);
      array.expand(/*fill=*/false);  // every value is copied below
      for (const Run& run : runs[t]) {
        array.copyValuesUnsafe(sources[run.source_leaf]->constAttributeArray(a),
                               PairIterator(&pairs[run.begin], &pairs[run.end]));
      }
      if (compact) array.compact();
    });
    release(a);
  }

  auto tree = std::make_shared<PointDataTree>();
  for (Leaf* leaf : targets) tree->addLeaf(leaf);
  view.grid->setTree(tree);
}

}  // namespace probedeform::vdb
