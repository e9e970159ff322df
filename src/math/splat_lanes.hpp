#pragma once
// The lanes of a splat block (math/splat_block.hpp) as GCC generic vectors: N lanes of T as
// N / W vectors of the instruction set's width W, each operation that many independent
// vector instructions (which hides the latency of the divisions and square roots in the
// Jacobi sweeps' chain). Compares give all ones where true, in integer lanes of T's width.
// Private to math/splat_block.cpp and the float kernel (math/splat_block_float_kernel.inc):
// everything is always inlined into their per-instruction-set entry points, so no vector
// crosses a call, and in an anonymous namespace, so that no symbol compiled for one
// instruction set can stand in for another's. A helper is compiled for the target of the
// file that includes it: a generic vector's compares, combined with &, go lane by lane in a
// file compiled for less than AVX-512 even where the caller is (math/splat_block_float_*.cpp
// each have their own target flags).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace probedeform::detail::lanes {
namespace {  // NOLINT(cert-dcl59-cpp,google-build-namespaces): see above

#define PD_INLINE inline __attribute__((always_inline))

template <class T, std::size_t W, std::size_t N>
struct Lanes {
  static_assert(N % W == 0);
  using Scalar = T;
  using Native __attribute__((vector_size(sizeof(T) * W))) = T;
  static constexpr std::size_t kWidth = W, kLanes = N, kParts = N / W;
  Native part[kParts];
};

// The integer lanes of T's width (compares' results, masks).
template <class T>
using MaskScalar = std::conditional_t<sizeof(T) == 8, std::int64_t, std::int32_t>;
template <class V>
using MaskOf = Lanes<MaskScalar<typename V::Scalar>, V::kWidth, V::kLanes>;

template <class V, class F>
PD_INLINE V each(F f) {
  V r;
  for (std::size_t k = 0; k < V::kParts; ++k) r.part[k] = f(k);
  return r;
}

template <class V>
PD_INLINE V broadcast(typename V::Scalar x) {
  return each<V>([&](std::size_t) { return typename V::Native{} + x; });
}

// a op b lane by lane, and with either side a T broadcast to every lane.
#define PD_LANES_BROADCAST(op)                                                     \
  template <class T, std::size_t W, std::size_t N>                                 \
  PD_INLINE auto operator op(const Lanes<T, W, N>& a, std::type_identity_t<T> b) { \
    return a op broadcast<Lanes<T, W, N>>(b);                                      \
  }                                                                                \
  template <class T, std::size_t W, std::size_t N>                                 \
  PD_INLINE auto operator op(std::type_identity_t<T> a, const Lanes<T, W, N>& b) { \
    return broadcast<Lanes<T, W, N>>(a) op b;                                      \
  }
#define PD_LANES_OPERATOR(op)                                                          \
  template <class T, std::size_t W, std::size_t N>                                     \
  PD_INLINE auto operator op(const Lanes<T, W, N>& a, const Lanes<T, W, N>& b) {       \
    using R = Lanes<std::remove_cvref_t<decltype((a.part[0] op b.part[0])[0])>, W, N>; \
    R r;                                                                               \
    for (std::size_t k = 0; k < R::kParts; ++k) r.part[k] = a.part[k] op b.part[k];    \
    return r;                                                                          \
  }                                                                                    \
  PD_LANES_BROADCAST(op)
// Compares as an explicit select of all ones or zeros, in integer lanes of T's width.
#define PD_LANES_COMPARE(op)                                                                       \
  template <class T, std::size_t W, std::size_t N>                                                 \
  PD_INLINE auto operator op(const Lanes<T, W, N>& a, const Lanes<T, W, N>& b) {                   \
    using R = Lanes<MaskScalar<T>, W, N>;                                                          \
    R r;                                                                                           \
    const typename R::Native ones = typename R::Native{} - 1, zeros = typename R::Native{};        \
    for (std::size_t k = 0; k < R::kParts; ++k) r.part[k] = a.part[k] op b.part[k] ? ones : zeros; \
    return r;                                                                                      \
  }                                                                                                \
  PD_LANES_BROADCAST(op)
PD_LANES_OPERATOR(+)
PD_LANES_OPERATOR(-)
PD_LANES_OPERATOR(*)
PD_LANES_OPERATOR(/)
PD_LANES_OPERATOR(&)
PD_LANES_OPERATOR(|)
PD_LANES_OPERATOR(<<)
PD_LANES_OPERATOR(>>)
PD_LANES_COMPARE(<)
PD_LANES_COMPARE(>)
PD_LANES_COMPARE(<=)
PD_LANES_COMPARE(>=)
PD_LANES_COMPARE(==)
#undef PD_LANES_OPERATOR
#undef PD_LANES_COMPARE
#undef PD_LANES_BROADCAST

template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N> operator-(const Lanes<T, W, N>& a) {
  return each<Lanes<T, W, N>>([&](std::size_t k) { return -a.part[k]; });
}

template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N> operator~(const Lanes<T, W, N>& a) {
  static_assert(std::is_integral_v<T>);
  return each<Lanes<T, W, N>>([&](std::size_t k) { return ~a.part[k]; });
}

template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N>& operator*=(Lanes<T, W, N>& a, const Lanes<T, W, N>& b) {
  return a = a * b;
}

template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N>& operator|=(Lanes<T, W, N>& a, const Lanes<T, W, N>& b) {
  return a = a | b;
}

template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N>& operator&=(Lanes<T, W, N>& a, const Lanes<T, W, N>& b) {
  return a = a & b;
}

// m ? a : b, lane by lane.
template <class M, class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N> select(const Lanes<M, W, N>& m, const Lanes<T, W, N>& a, const Lanes<T, W, N>& b) {
  static_assert(sizeof(M) == sizeof(T));
  return each<Lanes<T, W, N>>([&](std::size_t k) { return m.part[k] ? a.part[k] : b.part[k]; });
}

// From and to a block's lanes (std::array<T, N>).
template <class V, class Array>
PD_INLINE V load(const Array& lanes) {
  static_assert(sizeof(V) == sizeof(Array));
  V v;
  std::memcpy(&v, lanes.data(), sizeof v);
  return v;
}

template <class V, class Array>
PD_INLINE void store(Array& lanes, const V& v) {
  static_assert(sizeof(V) == sizeof(Array));
  std::memcpy(lanes.data(), &v, sizeof v);
}

template <class T, std::size_t W, std::size_t N>
PD_INLINE T lane(const Lanes<T, W, N>& a, std::size_t l) {
  return a.part[l / W][l % W];
}

template <class T, std::size_t W, std::size_t N>
PD_INLINE bool any(const Lanes<T, W, N>& m) {
  auto bits = m.part[0];
  for (std::size_t k = 1; k < Lanes<T, W, N>::kParts; ++k) bits |= m.part[k];
  // Folded in halves down to 64 bits, each fold one vector instruction.
  std::uint64_t words[sizeof bits / 8];
  std::memcpy(words, &bits, sizeof bits);
  std::uint64_t all = 0;
  for (const std::uint64_t w : words) all |= w;
  return all != 0;
}

// Bit l for lane l where m is set.
template <class T, std::size_t W, std::size_t N>
PD_INLINE std::uint64_t lane_bits(const Lanes<T, W, N>& m) {
  static_assert(N <= 64);
  std::uint64_t bits = 0;
  for (std::size_t l = 0; l < N; ++l) bits |= lane(m, l) != 0 ? std::uint64_t{1} << l : 0;
  return bits;
}

// sqrt on every lane: through an array, whose loop GCC's vectoriser turns into the
// instruction set's square root (on the vector's lanes it would go lane by lane).
template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N> sqrt_lanes(const Lanes<T, W, N>& x) {
  T values[N];
  std::memcpy(values, &x, sizeof values);
  for (T& v : values) v = std::sqrt(v);
  Lanes<T, W, N> r;
  std::memcpy(&r, values, sizeof r);
  return r;
}

// |x| on every lane, by clearing the sign bits.
template <class T, std::size_t W, std::size_t N>
PD_INLINE Lanes<T, W, N> abs_lanes(const Lanes<T, W, N>& x) {
  using Mask = Lanes<MaskScalar<T>, W, N>;
  Mask bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits = bits & broadcast<Mask>(~(MaskScalar<T>{1} << (8 * sizeof(T) - 1)));
  Lanes<T, W, N> r;
  std::memcpy(&r, &bits, sizeof r);
  return r;
}

// f on every lane (a library call each: exp, log).
template <class V, class F>
PD_INLINE V map(V x, F f) {
  for (auto& p : x.part) {
    for (std::size_t l = 0; l < V::kWidth; ++l) p[l] = f(p[l]);
  }
  return x;
}

// The lanes of the column `index` (0, 1 or 2) picks of a row.
template <class M, class V>
PD_INLINE V pick(const M& index, const V& c0, const V& c1, const V& c2) {
  return select(index == 0, c0, select(index == 1, c1, c2));
}

// The number type of the harmonics' templates (sh_fit_band, apply_band) over lanes V.
template <class V>
struct ShLanes {
  V v;
  ShLanes() = default;
  explicit ShLanes(double x) : v(broadcast<V>(static_cast<typename V::Scalar>(x))) {}
  static ShLanes of(const V& x) {
    ShLanes lanes;
    lanes.v = x;
    return lanes;
  }
  friend ShLanes operator+(const ShLanes& a, const ShLanes& b) { return of(a.v + b.v); }
  friend ShLanes operator-(const ShLanes& a, const ShLanes& b) { return of(a.v - b.v); }
  friend ShLanes operator*(const ShLanes& a, const ShLanes& b) { return of(a.v * b.v); }
  ShLanes& operator+=(const ShLanes& b) {
    v = v + b.v;
    return *this;
  }
};

}  // namespace
}  // namespace probedeform::detail::lanes
