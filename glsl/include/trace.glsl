#ifndef MARCHER_TRACE_GLSL
#define MARCHER_TRACE_GLSL
// ---------------------------------------------------------------------------
// "Ray tracing 101": the lecture's analytic intersections, typos fixed.
// ---------------------------------------------------------------------------

struct Hit {
    vec3 pt;      // the hit point
    vec3 normal;  // unit outward normal there
    float t;      // distance along the ray; −1 for a miss
};

// The lecture's traceSphere. Fixed: `OdotO` (written `Odot0`), `t2` (written
// `t^2`), and the choice of root, which took t2 even when it was negative and t1
// was not; now the nearest root at t ≥ 0.
Hit trace_sphere(vec3 rayorig, vec3 raydir, vec3 pos, float radius) {
    float OdotD = dot(rayorig - pos, raydir);
    float OdotO = dot(rayorig - pos, rayorig - pos);
    float base = OdotD * OdotD - OdotO + radius * radius;
    if (base >= 0.0) {
        float root = sqrt(base);
        float t1 = -OdotD - root;
        float t2 = -OdotD + root;
        if (t1 >= 0.0 || t2 >= 0.0) {
            float t = t1 >= 0.0 ? t1 : t2;
            vec3 pt = rayorig + raydir * t;
            vec3 normal = normalize(pt - pos);
            return Hit(pt, normal, t);
        }
    }
    return Hit(vec3(0.0), vec3(0.0), -1.0);
}

// The half-space dot(p, n) + h ≤ 0 (n unit): where the ray enters it, or t = 0
// when the ray starts inside.
Hit trace_plane(vec3 rayorig, vec3 raydir, vec3 n, float h) {
    float s = dot(rayorig, n) + h;
    if (s <= 0.0) {
        return Hit(rayorig, n, 0.0);
    }
    float along = dot(raydir, n);
    if (along >= 0.0) {
        return Hit(vec3(0.0), vec3(0.0), -1.0);
    }
    float t = -s / along;
    return Hit(rayorig + raydir * t, n, t);
}
#endif
