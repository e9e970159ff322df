#pragma once
// What `deform --check` measures of the attributes that follow the deformation, beside the
// positions: each one the backend deformed against the CPU reference's, point by point, by
// a measure that fits its type (docs/cli.md, --check):
// - Magnitude (vectors, normals, points, matrices, J, a splat's spherical harmonics): the
//   largest distance between a point's components in the two, over the attribute's
//   largest magnitude in the reference (the distance itself where that is 0);
// - Angle (quaternions, either order): the angle in radians between the two rotations, a
//   quaternion and its negative being the same rotation (and a zero one only itself);
// - Covariance (a Gaussian splat's scale and rot): |Σ - Σ_ref| / |Σ_ref|, Frobenius norms,
//   per splat: the scale and rot numbers are ambiguous (math.md), Σ is not.
// A value NaN or infinite in one and not alike in the other (non_finite_match.hpp) is an
// infinite deviation at that point; a point whose values are non-finite alike is equal.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace probedeform {

enum class CheckMeasure { Magnitude, Angle, Covariance };

// The worst point of one attribute.
struct AttributeDeviation {
  std::string attribute;  // "v", "orient", "scale_0..2 rot_0..3 (covariance)", ...
  CheckMeasure measure = CheckMeasure::Magnitude;
  double deviation = 0.0;  // as the measure says; infinite for a non-finite difference
  std::size_t point = 0;   // in the file, where the deviation is largest
};

// "relative", "radians" or "relative (Frobenius)": what a measure's number is.
const char* check_measure_unit(CheckMeasure measure);

class AttributeCheck {
 public:
  // The index of attribute `name` measured by `measure`, added on first use: the same name
  // in a later batch or frame gives the same index.
  std::size_t attribute(const std::string& name, CheckMeasure measure);
  // One point's values: `checked` from the backend, `reference` from the CPU reference,
  // the same number of components (Covariance: scale_0..2 then rot w x y z).
  void add(std::size_t attribute, std::size_t point, std::span<const double> checked,
           std::span<const double> reference);
  // Another check's attributes (a later frame's), each keeping the worse of the two.
  void merge(const AttributeCheck& other);
  // Each attribute's worst point, in the order they were first named.
  std::vector<AttributeDeviation> deviations() const;
  bool empty() const { return entries_.empty(); }

 private:
  struct Entry {
    std::string name;
    CheckMeasure measure = CheckMeasure::Magnitude;
    double largest = 0.0;  // distance, angle or relative error
    std::size_t largest_point = 0;
    double largest_magnitude = 0.0;  // Magnitude: of the reference's values
    bool non_finite = false;         // a non-finite difference, first at non_finite_point
    std::size_t non_finite_point = 0;
  };
  std::vector<Entry> entries_;
};

}  // namespace probedeform
