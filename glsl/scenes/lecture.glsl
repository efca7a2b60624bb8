// The lecture's primitives on a ground plane, written by hand: the baseline that
// generated scene code is measured against. Defines map() and albedo().

float map(vec3 p) {
    float d = sd_plane(p, vec3(0.0, 1.0, 0.0), 0.0);
    d = min(d, sd_sphere(p - vec3(-3.2, 1.0, 0.0), 1.0));
    d = min(d, sd_box(p - vec3(-0.9, 0.75, 0.4), vec3(0.75)));
    // The lecture's cylinder is infinite; a slab 0 ≤ y ≤ 2 caps it.
    d = min(d, max(sd_cylinder(p, vec3(1.3, -0.6, 0.6)), abs(p.y - 1.0) - 1.0));
    d = min(d, sd_torus(p - vec3(3.4, 0.4, 0.3), vec2(0.9, 0.4)));
    return d;
}

vec3 albedo(vec3 p) {
    float best = sd_plane(p, vec3(0.0, 1.0, 0.0), 0.0);
    vec3 color = vec3(0.55, 0.55, 0.5);
    float d = sd_sphere(p - vec3(-3.2, 1.0, 0.0), 1.0);
    if (d < best) { best = d; color = vec3(0.8, 0.15, 0.1); }
    d = sd_box(p - vec3(-0.9, 0.75, 0.4), vec3(0.75));
    if (d < best) { best = d; color = vec3(0.1, 0.45, 0.8); }
    d = max(sd_cylinder(p, vec3(1.3, -0.6, 0.6)), abs(p.y - 1.0) - 1.0);
    if (d < best) { best = d; color = vec3(0.15, 0.65, 0.2); }
    d = sd_torus(p - vec3(3.4, 0.4, 0.3), vec2(0.9, 0.4));
    if (d < best) { color = vec3(0.85, 0.6, 0.1); }
    return color;
}
