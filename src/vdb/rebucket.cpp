#include "vdb/rebucket.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include <openvdb/points/AttributeArray.h>
#include <openvdb/points/PointDataGrid.h>
#include <tbb/blocked_range.h>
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

// The points' new P, 3 floats each, in the points' old order: in memory of their own, or
// in the positions' memory (3 doubles a point), of which they take the first half; the
// second half is then given back to the system at once. Accessed as bytes, since there
// the same memory was read as doubles.
class OffsetsInVoxel {
 public:
  OffsetsInVoxel() = default;
  OffsetsInVoxel(std::span<const double> xyz, bool overwrite) : xyz_(xyz) {
    if (overwrite) {
      bytes_ = reinterpret_cast<unsigned char*>(const_cast<double*>(xyz.data()));
    } else {
      own_.resize(xyz.size() / 3);
      bytes_ = reinterpret_cast<unsigned char*>(own_.data());
    }
  }
  void set(std::uint64_t p, const openvdb::Vec3f& offset) {
    const float values[3] = {offset[0], offset[1], offset[2]};
    std::memcpy(bytes_ + kBytes * p, values, kBytes);
  }
  openvdb::Vec3f get(std::uint64_t p) const {
    float values[3];
    std::memcpy(values, bytes_ + kBytes * p, kBytes);
    return {values[0], values[1], values[2]};
  }
  // Gives back the whole pages of xyz's memory past the offsets (no longer read).
  void release_rest() {
    if (!own_.empty() || xyz_.empty()) return;
    const std::uintptr_t page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
    const auto begin = reinterpret_cast<std::uintptr_t>(bytes_ + kBytes * (xyz_.size() / 3));
    const auto end = reinterpret_cast<std::uintptr_t>(xyz_.data() + xyz_.size());
    const std::uintptr_t first = (begin + page - 1) / page * page, last = end / page * page;
    if (first < last) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
  }

 private:
  static constexpr std::size_t kBytes = 3 * sizeof(float);
  std::span<const double> xyz_;
  std::vector<openvdb::Vec3f> own_;
  unsigned char* bytes_ = nullptr;
};

// Step 2's first points, in order (see there), and its parallel grain.
constexpr std::uint64_t kInOrderPoints = std::uint64_t{1} << 16;
constexpr std::uint64_t kGrainPoints = std::uint64_t{1} << 14;

}  // namespace

void rebucket_points(PointGridView& view, std::span<const double> xyz, const std::function<void()>& release_xyz,
                     bool overwrite_xyz) {
  if (view.count == 0) return;
  if (view.count > std::numeric_limits<std::uint32_t>::max()) {
    // OpenVDB indexes a leaf's points with 32 bits; a grid of more is a 64-bit sort away.
    throw UnsupportedError("grid '" + view.grid->getName() + "': more than 2^32 points in one grid");
  }
  const openvdb::math::Transform& transform = view.grid->constTransform();
  const std::vector<Leaf*>& sources = view.leaves;
  const std::vector<openvdb::Index64>& offsets = view.offsets;
  auto first_of = [&](std::size_t l) -> std::uint64_t { return l == 0 ? 0 : offsets[l - 1]; };
  auto voxel_of = [&](std::uint64_t p) {  // step 1 only: step 2 overwrites xyz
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
  // Each old leaf's new leaves by index: its points look theirs up among these few.
  std::vector<std::vector<std::uint32_t>> targets_by_source(sources.size());
  tbb::parallel_for(std::size_t{0}, sources.size(), [&](std::size_t l) {
    for (const Coord& origin : origins_by_source[l]) {
      targets_by_source[l].push_back(
          static_cast<std::uint32_t>(std::lower_bound(origins.begin(), origins.end(), origin) - origins.begin()));
    }
  });

  // 2. Every point's new leaf and voxel (two arrays: 6 bytes a point, not 8), and its P
  // relative to that voxel as the float to store (12 bytes a point, `offsets_in_voxel`).
  std::vector<std::uint32_t> leaf_of(view.count);
  std::vector<std::uint16_t> voxel_in_leaf(view.count);
  OffsetsInVoxel offsets_in_voxel(xyz, overwrite_xyz);
  const auto code_max = fixed_point_max(descriptor->type(position).second);
  auto classify = [&](std::uint64_t begin, std::uint64_t end) {
    Coord last_origin(std::numeric_limits<int>::max());
    std::uint32_t last_leaf = 0;
    std::size_t source = std::upper_bound(offsets.begin(), offsets.end(), begin) - offsets.begin();
    for (std::uint64_t p = begin; p < end; ++p) {
      while (p >= offsets[source]) ++source;
      const openvdb::Vec3d index = transform.worldToIndex(openvdb::Vec3d(xyz[3 * p], xyz[3 * p + 1], xyz[3 * p + 2]));
      const Coord voxel = Coord::round(index);
      const Coord origin = voxel & ~(Leaf::DIM - 1);
      if (origin != last_origin) {  // points of a leaf mostly stay together
        last_origin = origin;
        // Step 1 listed this origin among its old leaf's (the same arithmetic on the same xyz).
        const auto& candidates = origins_by_source[source];
        const auto found = std::find(candidates.begin(), candidates.end(), origin);
        last_leaf = found != candidates.end()
                        ? targets_by_source[source][found - candidates.begin()]
                        : static_cast<std::uint32_t>(std::lower_bound(origins.begin(), origins.end(), origin) -
                                                     origins.begin());
      }
      leaf_of[p] = last_leaf;
      voxel_in_leaf[p] = static_cast<std::uint16_t>(Leaf::coordToOffset(voxel));
      const openvdb::Vec3d offset = index - voxel.asVec3d();
      offsets_in_voxel.set(
          p, openvdb::Vec3f(offset_for_nearest_code(offset[0], code_max), offset_for_nearest_code(offset[1], code_max),
                            offset_for_nearest_code(offset[2], code_max)));
    }
  };
  // In xyz's own memory point p's offset (bytes 12p..) lands where points p/2.. were: the
  // first points go in order, then blocks [a, 2a) in parallel, whose writes reach only
  // points of earlier blocks.
  std::uint64_t done = std::min<std::uint64_t>(view.count, kInOrderPoints);
  classify(0, done);
  while (done < view.count) {
    const std::uint64_t end = std::min(view.count, 2 * done);
    tbb::parallel_for(tbb::blocked_range<std::uint64_t>(done, end, kGrainPoints),
                      [&](const auto& range) { classify(range.begin(), range.end()); });
    done = end;
  }
  offsets_in_voxel.release_rest();
  decltype(origins_by_source)().swap(origins_by_source);  // frees them (assigning {} would keep the capacity)
  decltype(targets_by_source)().swap(targets_by_source);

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
    // Each point's index in the new leaf, and the old leaf it comes from. by_leaf lists a
    // new leaf's points in their old order, so the old leaves come in order: runs of them.
    std::array<Index, kVoxels> next{};
    std::copy(voxel_end.begin(), voxel_end.end() - 1, next.begin());
    std::uint32_t source = 0;
    for (std::uint64_t k = begin; k < end; ++k) {
      const std::uint64_t p = by_leaf[k];
      if (k == begin || p >= offsets[source]) {
        source =
            static_cast<std::uint32_t>(std::upper_bound(offsets.begin() + source, offsets.end(), p) - offsets.begin());
        runs[t].push_back({source, k, k});
      }
      pairs[k] = {static_cast<Index>(p - first_of(source)), next[voxel_in_leaf[p]]++};
      runs[t].back().end = k + 1;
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

  // 4. P, relative to each point's new voxel.
  tbb::parallel_for(std::size_t{0}, targets.size(), [&](std::size_t t) {
    Leaf& leaf = *targets[t];
    openvdb::points::AttributeWriteHandle<openvdb::Vec3f> handle(leaf.attributeArray(position));
    for (const Run& run : runs[t]) {
      const std::uint64_t first = first_of(run.source_leaf);
      for (std::uint64_t k = run.begin; k < run.end; ++k)
        handle.set(pairs[k].target, offsets_in_voxel.get(first + pairs[k].source));
    }
  });
  offsets_in_voxel = OffsetsInVoxel();
  if (release_xyz) release_xyz();

  // 5. The other attributes, one at a time; each old array is released once copied.
  for (std::size_t a = 0; a < descriptor->size(); ++a) {
    if (a == position) continue;
    // Delay-loaded arrays are read here, once each, before several new leaves copy from them.
    tbb::parallel_for(std::size_t{0}, sources.size(),
                      [&](std::size_t l) { sources[l]->constAttributeArray(a).loadData(); });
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
