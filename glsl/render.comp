#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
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
#include "cone.glsl"
#include "dispatch.glsl"

// Linear RGBA per pixel, row-major. A storage buffer, not a storage image: on
// lavapipe an imageStore to rgba32f took about 15% of a single-thread frame.
layout(std430, set = 0, binding = BINDING_COLORS) writeonly buffer Colors {
    vec4 colors[];
};
// The same buffer with SRGB8: one packed sRGB 8-bit colour a pixel (store.glsl).
layout(std430, set = 0, binding = BINDING_COLORS) writeonly buffer Srgb8Colors {
    uint srgb8_colors[];
};

void main() {
    load_frame();
    load_scene_params();
    // The band of rows this frame holds; its pixels are the image's from row first_row on.
    uvec2 size = uvec2(uint(iResolution.x), rows);
    uvec2 pixel = invocation_pixel();
    uint pass = 0u;
    // The passes stop at the band's last row: a stack of tiles the band
    // ends in would otherwise run its passes below it under an empty mask.
    [[dont_unroll]] do {
        if (pixel.x < size.x && pixel.y < size.y) {
            uvec2 image_pixel = pixel + uvec2(0u, first_row);
            reset_counters();
            march_start = cone_start(image_pixel);
            PixelResult r = render_pixel(image_pixel);
            count_cone(image_pixel);
            uint cut = cut_short();
            uint index = pixel.y * size.x + pixel.x;
            if (SRGB8 != 0u) {
                srgb8_colors[index] = srgb8_pack(r.color, cut);
            } else {
                colors[index] = vec4(r.color, color_alpha(cut));
            }
            store_pixel(pixel, r, cut);
        }
        pass++;
        pixel.y += gl_WorkGroupSize.y;
    } while (pass < PIXEL_PASSES && pixel.y < size.y);
}
