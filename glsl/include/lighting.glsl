#ifndef MARCHER_LIGHTING_GLSL
#define MARCHER_LIGHTING_GLSL
// ---------------------------------------------------------------------------
// The shading model, shared by the renderer (shade.glsl) and the naive baseline
// (naive.comp), so both draw the same picture: ambient light (occluded when AO
// is on), and per light a Lambert term times its shadow and a Blinn-Phong
// highlight, then fog. Each includer defines shadow() and ambient_occlusion()
// its own way. Needs uniforms.glsl, options.glsl, lights.glsl, material.glsl.
// ---------------------------------------------------------------------------
float shadow(vec3 pt, vec3 dir, float dist, float k);
float ambient_occlusion(vec3 p, vec3 n);

// The unit direction l from p towards light i, and how far the light is.
void light_ray(uint i, vec3 p, out vec3 l, out float dist) {
    bool directional = lights[i].kind.x != 0.0;
    vec3 to_light = directional ? lights[i].position.xyz : lights[i].position.xyz - p;
    dist = directional ? max_dist : length(to_light);
    l = directional ? to_light : to_light / dist;
}

// Lights the surface at p (normal n, seen along rd).
vec3 shade_surface(vec3 p, vec3 shadow_from, vec3 n, vec3 rd, Material mat) {
    vec3 ambient = ambient_color.rgb;
    if (AO != 0u) {
        ambient *= ambient_occlusion(p, n);
    }
    vec3 diffuse = vec3(0.0);
    vec3 highlight = vec3(0.0);
    // Tested at the end: a loop whose body holds loops (the shadow's) costs
    // llvmpipe less so (docs/performance.md).
    uint i = 0u;
    if (light_count > 0u) do {
        vec3 l;
        float dist;
        light_ray(i, p, l, dist);
        float n_dot_l = dot(n, l);
        // No shadow ray is marched for a light behind the surface.
        if (n_dot_l > 0.0) {
            vec3 light = lights[i].color.rgb * lights[i].position.w * shadow(shadow_from, l, dist, lights[i].color.w);
            diffuse += light * n_dot_l;
            if (mat.specular > 0.0) {
                vec3 h = normalize(l - rd);
                highlight += light * mat.specular * pow(max(dot(n, h), 0.0), 32.0);
            }
        }
        i++;
    } while (i < light_count);
    return mat.color * (ambient + diffuse) + highlight;
}

// Fog over distance t along the ray (density fog.w; 0: none).
vec3 apply_fog(vec3 color, float t) {
    return fog.w > 0.0 ? mix(fog.rgb, color, exp(-fog.w * t)) : color;
}
#endif
