#ifndef MARCHER_SHADE_GLSL
#define MARCHER_SHADE_GLSL
// ---------------------------------------------------------------------------
// From pixel to colour: camera ray, march, normal, Lambert light, soft shadow.
// Shared by every entry shader. Needs uniforms.glsl, the scene's map() and
// scene_material(), and includes the rest itself.
// ---------------------------------------------------------------------------
#include "camera.glsl"
#include "march.glsl"

// The lecture's normal: forward differences of the distance field.
vec3 normal_forward(vec3 p, float d) {
    float h = normal_h;
    vec3 g = vec3(map(vec3(p.x + h, p.y, p.z)) - d,
                  map(vec3(p.x, p.y + h, p.z)) - d,
                  map(vec3(p.x, p.y, p.z + h)) - d);
    float len = length(g);
    // A vanishing gradient (a crease or medial axis) must not give NaN.
    return len > 0.0 ? g / len : vec3(0.0, 1.0, 0.0);
}

// The lecture's soft shadow towards a point light: the ray from pt to the light
// is attenuated by k·d/t, the nearest approach relative to distance travelled.
float soft_shadow(vec3 pt, vec3 light_pos, float k) {
    vec3 to_light = light_pos - pt;
    float light_dist = length(to_light);
    vec3 dir = to_light / light_dist;
    float kd = 1.0;
    uint steps = 0u;
    for (float t = shadow_start; t < light_dist && steps < shadow_steps && kd > 0.001;) {
        float d = abs(map(pt + t * dir));
        if (d < eps) {
            kd = 0.0;
        } else {
            kd = min(kd, k * d / t);
        }
        t += d;
        steps++;
    }
    return kd;
}

struct PixelResult {
    vec3 color;   // linear RGB
    float depth;  // distance along the ray; +inf for a miss
    uint steps;   // primary-ray march steps
};

PixelResult render_pixel(uvec2 pixel) {
    vec3 ro = iRayOrigin.xyz;
    vec3 rd = getRayDir(iRayDir.xyz, iRayUp.xyz, pixel_tex_coord(pixel));
    MarchResult m = march(ro, rd);
    if (!m.hit) {
        return PixelResult(sky_color.rgb, uintBitsToFloat(0x7f800000u), m.steps);
    }
    vec3 p = ro + rd * m.t;
    vec3 n = normal_forward(p, map(p));
    Material mat = scene_material(p);
    vec3 diffuse = ambient_color.rgb;
    vec3 highlight = vec3(0.0);
    for (uint i = 0u; i < light_count; i++) {
        vec3 l = normalize(light_position[i].xyz - p);
        float n_dot_l = dot(n, l);
        // No shadow ray is marched for a light behind the surface.
        if (n_dot_l <= 0.0) {
            continue;
        }
        float shadow = soft_shadow(p, light_position[i].xyz, light_color[i].w);
        vec3 light = light_color[i].rgb * light_position[i].w * shadow;
        diffuse += light * n_dot_l;
        if (mat.specular > 0.0) {
            vec3 h = normalize(l - rd);
            highlight += light * mat.specular * pow(max(dot(n, h), 0.0), 32.0);
        }
    }
    return PixelResult(mat.color * diffuse + highlight, m.t, m.steps);
}
#endif
