// Per-point probe weights in float32: the GLSL twin of src/weights/point_weights.cpp
// (falloff_weights, normalise_weights, evaluate_curve; the scale step of point_weights).
//
// The C++ keeps a weight vector per point; a shader cannot, for the probe count is a push
// constant. So each ramp is evaluated twice over the probes: pass 1 (ramp_sums_add) gathers
// what normalisation needs (Σw; the running maximum and Σ exp(w - max) for softmax; the
// first on-centre probe of the inverse falloff), pass 2 (ramp_weight) recomputes each raw
// weight from the squared distance and normalises it on the fly, for the blend to
// accumulate. What both passes read of a probe is in WeightProbe.
//
// Expects the including shader to declare `float frame_float(uint at)` (float `at` of the
// frame buffer: the curves), `float record_float(uint probe, uint k)` (float k of a probe's
// record, k a constant) and deform_layout.h's constants.
#ifndef PROBEDEFORM_WEIGHTS_GLSL
#define PROBEDEFORM_WEIGHTS_GLSL

#include "scalar.glsl"  // and float_maths.h: kFloatMinNormal, kMaxInverseWeight

// One ramp's settings: falloff and normalisation are specialisation constants (so every
// branch on them folds away), power and the curve come from the push constants.
struct Ramp {
  uint falloff;
  uint normalisation;
  bool square_power;  // specialisation constant: power is known to be 2
  float power;
  uint curve_offset;  // in floats, into the frame buffer
  uint curve_count;   // (u, f) points, >= 1 for the curve falloff
};

// What the weights read of probe i's record.
struct WeightProbe {
  vec3 centre;            // c_i - o
  float radius;           // r_i
  float strength;         // s_i
  float strength_radius;  // s_i r_i
  float on_centre;        // max((1e-12 r_i)², kFloatMinNormal)
};

WeightProbe load_weight_probe(uint p) {
  WeightProbe w;
  w.centre = vec3(record_float(p, kProbeCentre), record_float(p, kProbeCentre + 1u),
                  record_float(p, kProbeCentre + 2u));
  w.radius = record_float(p, kProbeRadius);
  w.strength = record_float(p, kProbeStrength);
  w.strength_radius = record_float(p, kProbeStrengthRadius);
  w.on_centre = max(record_float(p, kProbeOnCentre), kFloatMinNormal);
  return w;
}

// f(u) of a curve: piecewise linear through its (u, f) points, clamped to the end values
// (evaluate_curve). Segment by segment, so that a point takes the lerp of the segment whose
// upper end is the first u_j > u, and f_j exactly at an interior u_j. Straight-line code for
// kMaxCurvePoints points (a loop inside the probe loops would keep the driver from
// unrolling those, see deform_points.comp), at indices clamped to the curve: a segment past
// its end repeats the last point, where u > u_lo fails or f is f_last already, so it changes
// nothing. Longer curves are a precondition failure (deform_points.comp makes them NaN).
// The lerp is taken only where u_lo < u < u_hi; elsewhere (a repeated u, the repeated last
// point) its divisor is 1, so no 0/0 is ever computed (see "No Inf, no NaN" in scalar.glsl).
#define PROBEDEFORM_CURVE_SEGMENT(J)                                          \
  {                                                                           \
    const uint at = offset + 2u * min((J), last);                             \
    const float u_hi = frame_float(at);                                       \
    const float f_hi = frame_float(at + 1u);                                  \
    const float width = u_hi - u_lo;                                          \
    const float s = (u - u_lo) / (width > 0.0 ? width : 1.0);                 \
    f = u > u_lo ? (u >= u_hi ? f_hi : f_lo + s * (f_hi - f_lo)) : f;         \
    u_lo = u_hi;                                                              \
    f_lo = f_hi;                                                              \
  }

float evaluate_curve(uint offset, uint count, float u) {
  const uint last = max(count, 1u) - 1u;
  float u_lo = frame_float(offset);
  float f_lo = frame_float(offset + 1u);
  float f = f_lo;  // u <= u_0
  PROBEDEFORM_CURVE_SEGMENT(1u) PROBEDEFORM_CURVE_SEGMENT(2u) PROBEDEFORM_CURVE_SEGMENT(3u)
  PROBEDEFORM_CURVE_SEGMENT(4u) PROBEDEFORM_CURVE_SEGMENT(5u) PROBEDEFORM_CURVE_SEGMENT(6u)
  PROBEDEFORM_CURVE_SEGMENT(7u) PROBEDEFORM_CURVE_SEGMENT(8u) PROBEDEFORM_CURVE_SEGMENT(9u)
  PROBEDEFORM_CURVE_SEGMENT(10u) PROBEDEFORM_CURVE_SEGMENT(11u) PROBEDEFORM_CURVE_SEGMENT(12u)
  PROBEDEFORM_CURVE_SEGMENT(13u) PROBEDEFORM_CURVE_SEGMENT(14u) PROBEDEFORM_CURVE_SEGMENT(15u)
  return f;
}
#undef PROBEDEFORM_CURVE_SEGMENT

// The raw falloff weight of one probe at squared distance d2 (falloff_weights' loops). For
// the inverse falloff d2 must come floored at p.on_centre (floored_squared_distance), so
// that the weight stays finite however close the point is to a centre.
float falloff_weight(Ramp ramp, WeightProbe p, float d2) {
  // Unless the specialisation constant says so, p = 2 is a select between both forms: the
  // pow is paid for even then.
  const bool square = ramp.square_power || ramp.power == 2.0;
  if (ramp.falloff == kFalloffInverse) {
    // d^-p from d² without a square root in the default p = 2. Capped, so that the floored
    // distance of an on-centre point keeps a finite weight at any power (1e24 s/r at p = 2;
    // d^-p would overflow float from p = 4): the sums of the single pass stay finite. A
    // magnitude of 2^126 or more is capped before it is formed, so that no quotient or
    // product overflows to +inf on the way (kFloatMinNormal = 2^-126): at p = 2 by flooring
    // d² at |s r| 2^-126, where the quotient is ±2^126; the cap takes both alike.
    const float magnitude = abs(p.strength_radius) * kFloatMinNormal;
    float inverse;
    if (square) {
      inverse = p.strength_radius / max(d2, magnitude);
    } else {
      bool huge;
      const float power = pow_accurate(d2, -0.5 * ramp.power, huge);
      const bool capped = huge || magnitude * power >= 1.0;
      inverse = capped ? sign(p.strength_radius) * kMaxInverseWeight : p.strength_radius * power;
    }
    return clamp(inverse, -kMaxInverseWeight, kMaxInverseWeight);
  }
  if (ramp.falloff == kFalloffCutoff) {
    const float d = sqrt(d2);
    // Floored so that pow_accurate sees a normal x; d >= r is discarded anyway. x^p <= 1,
    // but the reduction of pow_accurate breaks down beyond p = 256 (its exp leaves the
    // range): such a weight is out of range, as the infinity it stood for was.
    const float x = max((p.radius - d) / p.radius, kFloatMinNormal);
    bool huge = false;
    const float power = square ? x * x : pow_accurate(x, ramp.power, huge);
    g_out_of_range = g_out_of_range || (d < p.radius && huge);
    return d < p.radius ? p.strength * power : 0.0;
  }
  return p.strength * evaluate_curve(ramp.curve_offset, ramp.curve_count, sqrt(d2) / p.radius);
}

// Pass 1's sums of one ramp.
struct RampSums {
  float total;       // linear, cap: Σ w; softmax: Σ exp(w - largest)
  float largest;     // softmax: max w so far, where has_largest
  bool has_largest;  // softmax: a probe was added (no -inf to start the maximum from)
  uint hit;          // inverse: the first probe with d < 1e-12 r, or 0xffffffff
};

RampSums ramp_sums_init() { return RampSums(0.0, 0.0, false, 0xffffffffu); }

// The squared distance floored at the on-centre threshold, and whether it was below it
// (then probe i takes the weight alone, if it is the first such probe).
float floored_squared_distance(Ramp ramp, WeightProbe p, float d2, out bool on_centre) {
  on_centre = ramp.falloff == kFalloffInverse && d2 < p.on_centre;
  return ramp.falloff == kFalloffInverse ? max(d2, p.on_centre) : d2;
}

// Probe i's share of the sums.
void ramp_sums_add(inout RampSums s, Ramp ramp, float raw, bool on_centre, uint i) {
  if (ramp.falloff == kFalloffInverse) s.hit = min(s.hit, on_centre ? i : 0xffffffffu);
  if (ramp.normalisation == kNormalisationLinear || ramp.normalisation == kNormalisationCap) {
    s.total += raw;
  } else if (ramp.normalisation == kNormalisationSoftmax) {
    // Online softmax: Σ exp(w - max) rescaled whenever the maximum moves, one exp a probe
    // (its argument <= 0). The first probe sets the maximum by the flag: total = 0·e + 1 = 1
    // for any finite e, so the sums are those of a start at -inf, without an infinity.
    const float e = exp_nonpositive(-abs(raw - s.largest));
    const bool larger = !s.has_largest || raw > s.largest;
    s.total = larger ? s.total * e + 1.0 : s.total + e;
    s.largest = larger ? raw : s.largest;
    s.has_largest = true;
  }
}

// What pass 2 needs to turn a raw weight into the final one: w = raw · factor (softmax:
// exp(raw - largest) · factor), or, at an on-centre point, scale for the hit probe and 0
// for the others (normalisation skipped). scale = clamp(mask, 0, 1) · envelope.
struct RampNormaliser {
  float factor;
  float largest;
  uint hit;
  float scale;
};

RampNormaliser ramp_normaliser(Ramp ramp, RampSums s, float scale) {
  float divisor = 1.0;  // none
  // Linear: Σw of at least the smallest normal float, so that scale / Σw stays finite on a
  // device that keeps denormals (one that flushes them, like lavapipe, sees 0 there
  // anyway). Softmax: total >= 1 once a probe was added; with none (a point outside the
  // grid) nothing is normalised, and the divisor 1 keeps the unused factor finite.
  if (ramp.normalisation == kNormalisationLinear) divisor = s.total >= kFloatMinNormal ? s.total : 1.0;
  if (ramp.normalisation == kNormalisationCap) divisor = s.total > 1.0 ? s.total : 1.0;
  if (ramp.normalisation == kNormalisationSoftmax) divisor = s.has_largest ? s.total : 1.0;
  // At a hit, the hit probe takes the scale and every other weight is 0 (ramp_weight).
  const float factor = s.hit != 0xffffffffu ? 0.0 : scale / divisor;
  return RampNormaliser(factor, s.largest, s.hit, scale);
}

// Probe i's final weight.
float ramp_weight(Ramp ramp, RampNormaliser n, float raw, uint i) {
  const float normalised = ramp.normalisation == kNormalisationSoftmax
                               ? exp_nonpositive(raw - n.largest) * n.factor
                               : raw * n.factor;
  return (ramp.falloff == kFalloffInverse && i == n.hit) ? n.scale : normalised;
}

#endif  // PROBEDEFORM_WEIGHTS_GLSL
