#version 450
// The floor of the Vulkan backend (`probedeform bench`; src/gpu/transform_floor.hpp):
// every point x -> A x + t with one matrix, in float32, one invocation per point, reading and
// writing the same float arrays (x0 y0 z0 x1 ...) as deform_points.comp. No weights, no blend:
// what the device takes to stream a chunk of points through a shader at all.
layout(local_size_x_id = 0) in;

layout(std430, set = 0, binding = 0) readonly buffer Rest { float rest[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Deformed { float deformed[]; };

// The rows of [A | t] and the point count.
layout(push_constant) uniform Push {
  vec4 row0;
  vec4 row1;
  vec4 row2;
  uint points;
} push;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= push.points) return;
  const vec4 x = vec4(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2], 1.0);
  deformed[3 * i] = dot(push.row0, x);
  deformed[3 * i + 1] = dot(push.row1, x);
  deformed[3 * i + 2] = dot(push.row2, x);
}
