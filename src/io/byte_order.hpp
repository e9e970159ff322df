#pragma once
// Loading and storing scalars at unaligned addresses in either byte order, for binary PLY.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace probedeform::io::detail {

template <class T>
T byte_swapped(T value) {
  static_assert(sizeof(T) == 1 || sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8);
  if constexpr (sizeof(T) == 1) {
    return value;
  } else {
    // Through an unsigned integer of the same size, so floats swap bit-exactly.
    using Bits = std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                    std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;
    Bits bits;
    std::memcpy(&bits, &value, sizeof bits);
    if constexpr (sizeof(T) == 2) bits = __builtin_bswap16(bits);
    if constexpr (sizeof(T) == 4) bits = __builtin_bswap32(bits);
    if constexpr (sizeof(T) == 8) bits = __builtin_bswap64(bits);
    std::memcpy(&value, &bits, sizeof bits);
    return value;
  }
}

// Reads a T at `source`; `swap` when the file's byte order is not the machine's.
template <class T>
T load_scalar(const std::byte* source, bool swap) {
  T value;
  std::memcpy(&value, source, sizeof value);
  return swap ? byte_swapped(value) : value;
}

template <class T>
void store_scalar(std::byte* target, T value, bool swap) {
  if (swap) value = byte_swapped(value);
  std::memcpy(target, &value, sizeof value);
}

}  // namespace probedeform::io::detail
