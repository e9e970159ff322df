#pragma once
// The rotation group SO(3) and its Lie algebra so(3), rotation vectors ω with |ω| the angle
// in radians (Kaji & Liu 2014, section 3.3; math.md "Parameters").
#include "math/types.hpp"

namespace probedeform {

// [w]x: the skew matrix with [w]x v = w x v.
Mat3 skew(const Vec3& w);

// exp([ω]x) by Rodrigues' formula (math/so3_closed_form.hpp), with Taylor series below
// small angles so that exp_so3(1e-8 axis) is accurate to rounding.
Mat3 exp_so3(const Vec3& omega);

// The principal log: |ω| <= π. At an angle of exactly π either axis sign is a valid log;
// the result is deterministic for the same R.
Vec3 log_so3(const Mat3& rotation);

// The log of R (one of ω_principal's axis times θ + 2πk, or any direction at R = I)
// nearest to `near`: how a rig keeps 720 degrees two full turns.
Vec3 log_so3_near(const Mat3& rotation, const Vec3& near);

}  // namespace probedeform
