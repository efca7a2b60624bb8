// A unit sphere resting on the ground plane at (0, 1, 0): the test scene with
// analytic answers. Defines map() and albedo().

float map(vec3 p) {
    return min(sd_plane(p, vec3(0.0, 1.0, 0.0), 0.0), sd_sphere(p - vec3(0.0, 1.0, 0.0), 1.0));
}

vec3 albedo(vec3 p) {
    return sd_sphere(p - vec3(0.0, 1.0, 0.0), 1.0) < sd_plane(p, vec3(0.0, 1.0, 0.0), 0.0)
        ? vec3(0.8, 0.2, 0.15)
        : vec3(0.6);
}
