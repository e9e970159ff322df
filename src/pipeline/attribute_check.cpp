#include "pipeline/attribute_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "math/splat_covariance.hpp"
#include "pipeline/non_finite_match.hpp"

namespace probedeform {

namespace {

double length(std::span<const double> v) {
  double squares = 0.0;
  for (const double x : v) squares += x * x;
  return std::sqrt(squares);
}

// The angle between the rotations of two quaternions (neither need be unit): four times the
// half chord's arcsine between the unit quaternions in one hemisphere, which keeps its
// precision where acos of their dot product loses it. Zero against zero is 0, zero against
// any other π.
double rotation_angle(std::span<const double> a, std::span<const double> b) {
  const double la = length(a), lb = length(b);
  if (la == 0.0 || lb == 0.0) return la == lb ? 0.0 : std::numbers::pi;
  double dot = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) dot += a[k] * b[k];
  const double sign = dot < 0.0 ? -1.0 : 1.0;
  double chord = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double d = a[k] / la - sign * b[k] / lb;
    chord += d * d;
  }
  return 4.0 * std::asin(std::min(1.0, std::sqrt(chord) / 2.0));
}

// Σ of scale_0..2, rot w x y z, its scales shifted by `shift` (Σ times e^(-2 shift)), so that
// the two splats compared are scaled alike and no exponential overflows.
Mat3 shifted_covariance(std::span<const double> splat, double shift) {
  SplatShape shape;
  shape.log_scale = Vec3(splat[0] - shift, splat[1] - shift, splat[2] - shift);
  shape.rotation = Vec4(splat[3], splat[4], splat[5], splat[6]);
  return splat_covariance(shape);
}

double covariance_error(std::span<const double> checked, std::span<const double> reference) {
  const double shift = std::max({reference[0], reference[1], reference[2]});
  const Mat3 a = shifted_covariance(checked, shift), b = shifted_covariance(reference, shift);
  const double norm = b.norm();
  const double difference = (a - b).norm();
  return norm > 0.0 ? difference / norm : difference;
}

}  // namespace

const char* check_measure_unit(CheckMeasure measure) {
  switch (measure) {
    case CheckMeasure::Magnitude:
      return "relative";
    case CheckMeasure::Angle:
      return "radians";
    case CheckMeasure::Covariance:
      return "relative (Frobenius)";
  }
  return "";
}

std::size_t AttributeCheck::attribute(const std::string& name, CheckMeasure measure) {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].name == name && entries_[i].measure == measure) return i;
  }
  Entry entry;
  entry.name = name;
  entry.measure = measure;
  entries_.push_back(entry);
  return entries_.size() - 1;
}

void AttributeCheck::add(std::size_t attribute, std::size_t point, std::span<const double> checked,
                         std::span<const double> reference) {
  Entry& entry = entries_.at(attribute);
  if (checked.size() != reference.size()) throw std::invalid_argument("AttributeCheck::add: sizes differ");
  if (entry.measure == CheckMeasure::Covariance && checked.size() != 7) {
    throw std::invalid_argument("AttributeCheck::add: a covariance takes scale_0..2 and rot_0..3");
  }
  unsigned flags = 0;
  const double distance = point_distance(checked, reference, flags);
  if (flags & kNonFiniteDifference) {
    if (!entry.non_finite) entry.non_finite_point = point;
    entry.non_finite = true;
    return;
  }
  if (entry.measure == CheckMeasure::Magnitude) {
    unsigned reference_flags = 0;
    const std::vector<double> zero(reference.size(), 0.0);
    const double magnitude = point_distance(reference, zero, reference_flags);
    entry.largest_magnitude = std::max(entry.largest_magnitude, magnitude);
    if (distance > entry.largest) {
      entry.largest = distance;
      entry.largest_point = point;
    }
    return;
  }
  if (flags & kNonFiniteAlike) return;  // equal, as far as values that are not numbers go
  const double deviation =
      entry.measure == CheckMeasure::Angle ? rotation_angle(checked, reference) : covariance_error(checked, reference);
  if (deviation > entry.largest || std::isnan(deviation)) {
    entry.largest = std::isnan(deviation) ? std::numeric_limits<double>::infinity() : deviation;
    entry.largest_point = point;
  }
}

void AttributeCheck::merge(const AttributeCheck& other) {
  for (const Entry& theirs : other.entries_) {
    Entry& ours = entries_[attribute(theirs.name, theirs.measure)];
    if (theirs.non_finite && !ours.non_finite) {
      ours.non_finite = true;
      ours.non_finite_point = theirs.non_finite_point;
    }
    ours.largest_magnitude = std::max(ours.largest_magnitude, theirs.largest_magnitude);
    if (theirs.largest > ours.largest) {
      ours.largest = theirs.largest;
      ours.largest_point = theirs.largest_point;
    }
  }
}

std::vector<AttributeDeviation> AttributeCheck::deviations() const {
  std::vector<AttributeDeviation> out;
  for (const Entry& entry : entries_) {
    AttributeDeviation d{entry.name, entry.measure, entry.largest, entry.largest_point};
    if (entry.measure == CheckMeasure::Magnitude && entry.largest_magnitude > 0.0) {
      d.deviation = entry.largest / entry.largest_magnitude;
    }
    if (entry.non_finite) {
      d.deviation = std::numeric_limits<double>::infinity();
      d.point = entry.non_finite_point;
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace probedeform
