#ifndef MARCHER_CAMERA_GLSL
#define MARCHER_CAMERA_GLSL
// ---------------------------------------------------------------------------
// The lecture's camera: a ray from the eye through the viewing plane.
// Needs uniforms.glsl.
// ---------------------------------------------------------------------------

// The lecture's getRayDir. texCoord runs (0,0) at the bottom-left corner of the
// picture to (1,1) at the top-right; p.x is stretched by the aspect ratio.
vec3 getRayDir(vec3 camDir, vec3 camUp, vec2 texCoord) {
    vec3 camSide = normalize(cross(camDir, camUp));
    vec2 p = 2.0 * texCoord - 1.0;
    p.x *= iResolution.x / iResolution.y;
    return normalize(p.x * camSide + p.y * camUp + iPlaneDist * camDir);
}

// Texture coordinate at the centre of a pixel. Image row 0 is the top of the
// picture, where texCoord.y is 1.
vec2 pixel_tex_coord(uvec2 pixel) {
    return vec2((float(pixel.x) + 0.5) * iResolution.z,
                1.0 - (float(pixel.y) + 0.5) * iResolution.w);
}
#endif
