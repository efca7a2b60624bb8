#ifndef MARCHER_MATERIAL_GLSL
#define MARCHER_MATERIAL_GLSL
// A surface material; scene code returns one from scene_material(p).
struct Material {
    vec3 color;      // linear base colour
    float specular;  // weight of the Blinn-Phong highlight
};
#endif
