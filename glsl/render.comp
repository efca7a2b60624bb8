#version 460
// Compute entry: one invocation per pixel. The workgroup size comes from
// specialisation constants 0 and 1, chosen by the host.
layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include "uniforms.glsl"
#include "options.glsl"
#include "outputs.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "shade.glsl"
#include "store.glsl"

layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D out_color;

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    uvec2 size = uvec2(iResolution.xy);
    if (pixel.x >= size.x || pixel.y >= size.y) {
        return;
    }
    PixelResult r = render_pixel(pixel);
    imageStore(out_color, ivec2(pixel), vec4(r.color, 1.0));
    store_pixel(pixel, r);
}
