#!/bin/sh
# Renders the picture of every row of docs/scene-format.md's vocabulary table into this
# folder: one small scene per item, each shape standing on a floor, lit the same.
#   sh docs/vocabulary/make.sh [path/to/marcher]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
render=${1:-"$here/../../target/release/marcher"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/../terrain.png" "$here/twirl.glsl" "$work/"

picture() { # name, shape lifted so it stands on the floor at y = 0
    cat > "$work/$1.scene" <<SCENE
camera eye=(2.6, 2.2, 3.6) look_at=(0, 0.55, 0) fov=40
light position=(4, 7, 5) shadow_k=12
material name=shape color=(0.85, 0.45, 0.2) specular=0.4
material name=other color=(0.2, 0.5, 0.85) specular=0.4
material name=floor color=(0.55, 0.56, 0.58)
sky color=(0.62, 0.72, 0.85)
union {
    plane normal=(0, 1, 0) material=floor
    union material=shape {
        $2
    }
}
SCENE
    "$render" "$work/$1.scene" --size 160x110 --output "$here/$1.png"
}

picture sphere 'translate by=(0, 0.8, 0) { sphere radius=0.8 }'
picture box 'translate by=(0, 0.6, 0) { box half=(0.8, 0.6, 0.5) }'
picture cylinder 'intersection { cylinder center=(0, 0) radius=0.5
        plane normal=(0, 1, 0) offset=-1.4 }'
picture torus 'translate by=(0, 0.3, 0) { torus major=0.75 minor=0.3 }'
picture capsule 'translate by=(0, 0.95, 0) { capsule height=1.1 radius=0.4 }'
picture round_box 'translate by=(0, 0.6, 0) { round_box half=(0.8, 0.6, 0.5) radius=0.2 }'
picture capped_cylinder 'translate by=(0, 0.6, 0) { capped_cylinder height=1.2 radius=0.6 }'
picture octahedron 'translate by=(0, 0.9, 0) { octahedron size=0.9 }'
picture box_frame 'translate by=(0, 0.6, 0) { box_frame half=(0.8, 0.6, 0.5) width=0.12 }'
picture ellipsoid 'translate by=(0, 0.5, 0) { ellipsoid radii=(0.9, 0.5, 0.6) }'
picture capped_cone 'translate by=(0, 0.6, 0) { capped_cone height=1.2 bottom=0.7 top=0.25 }'
picture round_cone 'translate by=(0, 0.55, 0) { round_cone height=0.9 bottom=0.55 top=0.25 }'
picture hex_prism 'translate by=(0, 0.5, 0) { hex_prism radius=0.6 height=1 }'
picture tri_prism 'translate by=(0, 0.5, 0) { tri_prism radius=0.45 height=1 }'
picture capped_torus 'translate by=(0, 0.25, 0) { capped_torus major=0.75 minor=0.25 angle=2.3 }'
picture link 'translate by=(0, 0.2, 0) { link length=0.8 major=0.45 minor=0.18 }'
picture solid_angle 'translate by=(0, 0.1, 0) { solid_angle angle=0.7 radius=1.1 }'
picture height_field 'height_field image="terrain.png" size=(2.2, 2.2) height=1'
picture plane 'plane normal=(0.3, 1, 0.2) offset=-0.3'
two='translate by=(-0.35, 0.7, 0) { sphere radius=0.6 }
        translate by=(0.35, 0.55, 0.1) { box half=(0.5, 0.5, 0.5) material=other }'
picture union "union { $two }"
picture intersection "intersection { $two }"
picture difference "difference { $two }"
picture smooth_union "smooth_union k=0.3 { $two }"
picture smooth_intersection "smooth_intersection k=0.2 { $two }"
picture smooth_difference "smooth_difference k=0.2 { $two }"
picture exp_smooth_union "exp_smooth_union k=0.12 { $two }"
picture pow_blend "pow_blend k=8 { $two }"
picture translate 'translate by=(0.4, 0.5, -0.3) { box half=(0.5, 0.5, 0.5) }'
picture rotate 'translate by=(0, 0.75, 0) { rotate axis=(1, 1, 0) angle=0.7 { box half=(0.6, 0.4, 0.4) } }'
picture rotate_euler 'translate by=(0, 0.75, 0) { rotate euler=(0.5, 0.6, 0.3) { box half=(0.6, 0.4, 0.4) } }'
picture scale 'translate by=(0, 0.6, 0) { scale factor=1.5 { torus major=0.5 minor=0.2 } }'
picture scale_xyz 'translate by=(0, 0.7, 0) { scale factor=(1.6, 0.9, 1) { sphere radius=0.6 } }'
picture mirror 'translate by=(0, 0.5, 0) { mirror normal=(1, 0, 0) { translate by=(0.55, 0, 0) {
        rotate axis=(0, 0, 1) angle=0.6 { box half=(0.4, 0.3, 0.3) } } } }'
picture round 'translate by=(0, 0.65, 0) { round radius=0.15 { box half=(0.6, 0.45, 0.35) } }'
picture onion 'translate by=(0, 0.75, 0) { intersection { onion thickness=0.06 { sphere radius=0.7 }
        plane normal=(0.6, 0.5, 1) offset=0 } }'
picture elongate 'translate by=(0, 0.3, 0) { elongate by=(0.5, 0, 0.2) { torus major=0.45 minor=0.25 } }'
picture matrix 'translate by=(0, 0.6, 0) { matrix { scale by=(1.5, 0.8, 1)
        rotate axis=(0, 0, 1) angle=0.5
        sphere radius=0.6 } }'
picture twist 'translate by=(0, 0.8, 0) { twist rate=1.5 { box half=(0.4, 0.8, 0.4) } }'
picture bend 'translate by=(0, 0.5, 0) { bend rate=0.8 { box half=(1, 0.15, 0.35) } }'
picture repeat 'translate by=(0, 0.2, 0) { repeat period=(0.6, 0, 0.6) count=(5, 0, 3) materials=(shape, other) sizes=(0.5, 1) {
        sphere radius=0.25 } }'
picture polar 'polar count=6 { translate by=(0.75, 0.3, 0) { rotate axis=(0, 1, 0) angle=0.5 {
        box half=(0.22, 0.3, 0.12) } } }'
picture glsl 'translate by=(0, 0.8, 0) { glsl file="twirl.glsl" function=sd_twirl bounds=(-0.5, -0.8, -0.5, 0.5, 0.8, 0.5) lipschitz=1.5 }'
