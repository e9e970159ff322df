#pragma once
// An allocator for large buffers (positions, batches of millions of points) that asks
// Linux for transparent huge pages (madvise, the kernel's default mode): one page fault
// per 2 MiB instead of one per 4 KiB. On virtual machines a fault costs microseconds, and
// filling a 10M-point frame's doubles faulted 180,000 times: about a fifth of a run.
// Small buffers go to the ordinary allocator.
#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace probedeform {

template <class T>
class HugePageAllocator {
 public:
  using value_type = T;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHugePage) return static_cast<T*>(::operator new(bytes));
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* memory = std::aligned_alloc(kHugePage, rounded);
    if (memory == nullptr) throw std::bad_alloc();
    ::madvise(memory, rounded, MADV_HUGEPAGE);  // advice only: without THP it is 4 KiB pages
    return static_cast<T*>(memory);
  }

  void deallocate(T* pointer, std::size_t n) {
    if (n * sizeof(T) < kHugePage) {
      ::operator delete(pointer);
    } else {
      std::free(pointer);
    }
  }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const {
    return true;
  }

 private:
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
};

template <class T>
using HugePageVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace probedeform
