// The lecture's primitives on a ground plane, written by hand: the baseline that
// generated code is measured against. Its twin in data, hand.scene beside this
// file, generates the same operations in the same order, so both render
// bit-identically (tests/generated.rs). Defines map(), material_id() and
// scene_material().
#include "sdf_primitives.glsl"

// Primitive evaluations and bounding-box tests of this invocation (--stats):
// map() and material_id() each evaluate the seven primitives below.
uint primitive_evals = 0u;
uint bound_tests = 0u;
uint skip_count = 0u;      // (no bound tests here)
uint coherent_skips = 0u;

const vec3 HAND_COLOR[5] = vec3[5](vec3(0.55, 0.55, 0.5), vec3(0.8, 0.15, 0.1), vec3(0.1, 0.45, 0.8),
                                   vec3(0.15, 0.65, 0.2), vec3(0.85, 0.6, 0.1));
const float HAND_SPECULAR[5] = float[5](0.0, 0.5, 0.2, 0.0, 0.3);

// The generated scenes' hook for reading their SceneParams once (none here).
void load_scene_params() {}

float map(vec3 p) {
    primitive_evals += 7u;
    float d = sd_plane(p, vec3(0.0, 1.0, 0.0), 0.0);
    d = min(d, sd_sphere(p - vec3(-3.2, 1.0, 0.0), 1.0));
    d = min(d, sd_box(p - vec3(-0.9, 0.75, 0.4), vec3(0.75, 0.75, 0.75)));
    // The lecture's cylinder is infinite; two planes cap it at y = 0 and y = 2.
    d = min(d, max(max(sd_cylinder(p, vec3(1.3, -0.6, 0.6)), sd_plane(p, vec3(0.0, 1.0, 0.0), -2.0)),
                   sd_plane(p, vec3(0.0, -1.0, 0.0), 0.0)));
    d = min(d, sd_torus(p - vec3(3.4, 0.4, 0.3), vec2(0.9, 0.4)));
    return d;
}

int material_id(vec3 p) {
    primitive_evals += 7u;
    float best = sd_plane(p, vec3(0.0, 1.0, 0.0), 0.0);
    int id = 0;
    float d = sd_sphere(p - vec3(-3.2, 1.0, 0.0), 1.0);
    if (d < best) { id = 1; }
    best = min(best, d);
    d = sd_box(p - vec3(-0.9, 0.75, 0.4), vec3(0.75, 0.75, 0.75));
    if (d < best) { id = 2; }
    best = min(best, d);
    d = max(max(sd_cylinder(p, vec3(1.3, -0.6, 0.6)), sd_plane(p, vec3(0.0, 1.0, 0.0), -2.0)),
            sd_plane(p, vec3(0.0, -1.0, 0.0), 0.0));
    if (d < best) { id = 3; }
    best = min(best, d);
    d = sd_torus(p - vec3(3.4, 0.4, 0.3), vec2(0.9, 0.4));
    if (d < best) { id = 4; }
    return id;
}

// Chosen by selects: llvmpipe reads a constant array at a per-pixel index lane
// by lane (codegen.rs, material_of).
Material scene_material_of(int id) {
    vec3 color = HAND_COLOR[0];
    float specular = HAND_SPECULAR[0];
    color = id == 1 ? HAND_COLOR[1] : color;
    color = id == 2 ? HAND_COLOR[2] : color;
    color = id == 3 ? HAND_COLOR[3] : color;
    color = id == 4 ? HAND_COLOR[4] : color;
    specular = id == 1 ? HAND_SPECULAR[1] : specular;
    specular = id == 2 ? HAND_SPECULAR[2] : specular;
    specular = id == 3 ? HAND_SPECULAR[3] : specular;
    specular = id == 4 ? HAND_SPECULAR[4] : specular;
    return Material(color, specular);
}

Material scene_material(vec3 p) {
    return scene_material_of(material_id(p));
}
