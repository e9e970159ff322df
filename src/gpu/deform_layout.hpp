#pragma once
// The shader's buffer layout (shaders/deform_layout.h, shared with GLSL) seen from C++,
// with the checks that keep the two languages in step.
#include <cstddef>

#include "deform_layout.h"
#include "math/blend.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform::gpu {

// std430 / push-constant offsets of DeformPush: every member is 4-byte scalars.
static_assert(sizeof(DeformPush) == 72);
static_assert(offsetof(DeformPush, envelope) == 16);
static_assert(offsetof(DeformPush, power) == 20);
static_assert(offsetof(DeformPush, curve_offset) == 32);
static_assert(offsetof(DeformPush, curve_count) == 44);
static_assert(offsetof(DeformPush, origin) == 56);
static_assert(offsetof(DeformPush, grid_offset) == 68);

// The shader's numbering of modes is the C++ enums'.
static_assert(kBlendLie == static_cast<uint>(BlendMode::Lie));
static_assert(kBlendLieOrigin == static_cast<uint>(BlendMode::LieOrigin));
static_assert(kBlendSe3 == static_cast<uint>(BlendMode::Se3));
static_assert(kBlendLog3 == static_cast<uint>(BlendMode::Log3));
static_assert(kBlendLog4 == static_cast<uint>(BlendMode::Log4));
static_assert(kBlendQuat == static_cast<uint>(BlendMode::Quat));
static_assert(kBlendDq == static_cast<uint>(BlendMode::Dq));
static_assert(kBlendLinear == static_cast<uint>(BlendMode::Linear));
static_assert(kFalloffInverse == static_cast<uint>(Falloff::Inverse));
static_assert(kFalloffCutoff == static_cast<uint>(Falloff::Cutoff));
static_assert(kFalloffCurve == static_cast<uint>(Falloff::Curve));
static_assert(kNormalisationLinear == static_cast<uint>(Normalisation::Linear));
static_assert(kNormalisationCap == static_cast<uint>(Normalisation::Cap));
static_assert(kNormalisationNone == static_cast<uint>(Normalisation::None));
static_assert(kNormalisationSoftmax == static_cast<uint>(Normalisation::Softmax));

// The storage buffers first, then the two texel views of the frame buffer, then its uniform
// block.
static_assert(kBindingFrame < kBindingStorageCount);
static_assert(kBindingRecordTexels == kBindingStorageCount);
static_assert(kBindingGridTexels == kBindingRecordTexels + 1);
static_assert(kBindingFrameUniform == kBindingGridTexels + 1);
static_assert(kBindingCount == kBindingFrameUniform + 1);

// The uniform block is whole vec4s (std140 strides a vec4 array by 16 bytes, so float k is
// component k % 4 of vec4 k / 4, as in the float array), and record p starts at vec4
// p · kProbeTexels, as at texel p · kProbeTexels (binding 6).
static_assert(kMinUniformFrameBytes % 16 == 0 && kMaxUniformFrameBytes % 16 == 0);
static_assert(kMinUniformFrameBytes <= kMaxUniformFrameBytes);

// A record is whole RGBA32F texels, so record p starts at texel p · kProbeTexels (binding 6).
static_assert(kProbeFloats % 4 == 0);
static_assert(kProbeTexels * 4 == kProbeFloats);

// The record's fields fit its stride, in order.
static_assert(kProbeDisplacement + 3 <= kProbeStretch);
static_assert(kProbeStretch + 6 <= kProbeModeData);
static_assert(kProbeModeData + 12 <= kProbeFloats);

// The grid's header fields fit before its cell starts, in order.
static_assert(kGridOrigin + 3 <= kGridInverseCellSize);
static_assert(kGridInverseCellSize + 1 <= kGridDims);
static_assert(kGridDims + 3 <= kGridIndices);
static_assert(kGridIndices + 1 <= kGridCellStart);

}  // namespace probedeform::gpu
