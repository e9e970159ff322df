#pragma once
// The one random generator of the project: tests, benchmarks and `bench`'s synthetic clouds
// draw from it, so that a seed means the same numbers everywhere, on every compiler and
// standard library (std::mt19937 is portable, but the std distributions drawn from it are
// not). splitmix64 (Steele, Lea and Flood 2014): a counter hashed by a 64-bit finaliser,
// so that a stream can start anywhere, e.g. one independent stream per point.
//
// It is a UniformRandomBitGenerator, so std's distributions accept it as well; uniform()
// and normal() are its own, and give the same numbers on every platform.
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace probedeform {

class SeededRandom {
 public:
  using result_type = std::uint64_t;

  explicit SeededRandom(std::uint64_t seed) : state_(seed * 0xD1B54A32D192ED03ULL) {}
  // Stream `index` of `seed`: independent of every other index's, in any order.
  SeededRandom(std::uint64_t seed, std::uint64_t index)
      : state_(seed * 0xD1B54A32D192ED03ULL ^ (index + 1) * 0x9E3779B97F4A7C15ULL) {}

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }
  result_type operator()() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  // Standard normal (Box-Muller; 1 - u keeps the logarithm finite).
  double normal() {
    const double u = 1.0 - uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * std::numbers::pi * v);
  }

 private:
  std::uint64_t state_;
};

}  // namespace probedeform
