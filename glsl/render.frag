#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
// Fragment entry: the same shade code as render.comp, one fragment per pixel of
// a fullscreen triangle. gl_FragCoord has its origin at the top-left in Vulkan,
// so row 0 is the top of the picture, as in compute.

#include "uniforms.glsl"
#include "options.glsl"
#include "outputs.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "shade.glsl"
#include "store.glsl"
#include "cone.glsl"

layout(location = 0) out vec4 out_color;

void main() {
    load_frame();
    load_scene_params();
    // The attachment holds the band of rows from first_row on.
    uvec2 pixel = uvec2(gl_FragCoord.xy);
    uvec2 image_pixel = pixel + uvec2(0u, first_row);
    march_start = cone_start(image_pixel);
    PixelResult r = render_pixel(image_pixel);
    count_cone(image_pixel);
    uint cut = cut_short();
    out_color = vec4(r.color, color_alpha(cut));
    store_pixel(pixel, r, cut);
}
