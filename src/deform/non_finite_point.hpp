#pragma once
// Nothing non-finite is written that was not read: a point with finite coordinates (and a
// mask that is not NaN) whose deformed position, or motion velocity, is NaN or infinite
// stops the call with NonFinitePointError, naming the point and, where one probe alone
// is the cause, that probe. Its caller prefixes the file (and shifts the index of a batch
// to the file's).
#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include "deform/deform_frame.hpp"
#include "util/error.hpp"

namespace probedeform {

class NonFinitePointError : public InputError {
 public:
  // "point 17: deformed to a non-finite position (probe 'tip')"; `result` is "position" or
  // "velocity", `probe` empty where no one probe is the cause.
  NonFinitePointError(std::size_t point, std::string result, std::string probe);

  std::size_t point() const { return point_; }
  const std::string& result() const { return result_; }
  const std::string& probe() const { return probe_; }
  // The same error for the point `offset` places on: a batch's point in its file.
  NonFinitePointError offset_by(std::size_t offset) const { return {point_ + offset, result_, probe_}; }

 private:
  std::size_t point_;
  std::string result_, probe_;
};

// The probe that alone makes the blend at x (mask times envelope `scale`) non-finite, or
// none. Of the probes with a weight there that is not 0 (any ramp): where the blend in
// double is not finite, the one without whose weight it is (of up to 64); where it is (a
// float backend's overflow), the one whose weight, parameters, strength, radius or map of
// x is not finite, or with `in_float` not within float's range. Exactly one, or none.
std::optional<std::size_t> culprit_probe(const DeformFrame& frame, const Vec3& x, double scale, bool in_float);

// The lowest point whose `result` (3N) is not finite while its rest position and mask are
// (PointKind Ordinary or Far), if any.
std::optional<std::size_t> first_non_finite(std::span<const double> rest, std::span<const double> mask,
                                            std::span<const double> result);

// Throws NonFinitePointError for point `point`, naming the culprit of `frame` (or the first
// of `frames` that has one).
[[noreturn]] void throw_non_finite(std::span<const DeformFrame* const> frames, std::span<const double> rest,
                                   std::span<const double> mask, std::size_t point, const std::string& result,
                                   bool in_float);

}  // namespace probedeform
