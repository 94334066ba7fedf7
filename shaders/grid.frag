#version 450
// Ground grid: anti-aliased lines every metre and every 25 cm, axis lines, faded with distance.

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport;
} frame;

layout(location = 0) in vec3 v_world;

layout(location = 0) out vec4 out_colour;

// Lines every `spacing` metres; `footprint` is the pixel's footprint on the ground, fwidth(p).
float grid_line(vec2 p, float spacing, vec2 footprint) {
    vec2 q = p / spacing;
    vec2 w = max(footprint / spacing, vec2(1e-6));
    vec2 g = abs(fract(q - 0.5) - 0.5) / w;
    return 1.0 - min(min(g.x, g.y), 1.0);
}

void main() {
    vec2 p = v_world.xz;
    vec2 footprint = fwidth(p); // before any discard
    // Most of the ground is far from every line: leave early. Every line (major, minor, axis)
    // lies on the 25 cm lattice and reaches at most 1.5 footprints from it; nothing shows where
    // the fade has gone (alpha <= 0.8 * fade).
    float fade = 1.0 - smoothstep(4.0, 14.0, length(p - frame.eye.xz));
    vec2 lattice = abs(fract(p * 4.0 - 0.5) - 0.5) / max(footprint * 4.0, vec2(1e-6));
    if (fade < 0.005 || min(lattice.x, lattice.y) >= 1.5) {
        discard;
    }
    float major = grid_line(p, 1.0, footprint);
    float minor = grid_line(p, 0.25, footprint) * 0.4;
    vec2 w = max(footprint, vec2(1e-6));
    float x_axis = 1.0 - min(abs(p.y) / w.y / 1.5, 1.0);
    float z_axis = 1.0 - min(abs(p.x) / w.x / 1.5, 1.0);
    vec3 c = vec3(0.42, 0.43, 0.45);
    float a = max(major * 0.55, minor * 0.55);
    if (x_axis > 0.0) {
        c = mix(c, vec3(0.55, 0.22, 0.22), x_axis);
        a = max(a, x_axis * 0.8);
    }
    if (z_axis > 0.0) {
        c = mix(c, vec3(0.22, 0.45, 0.25), z_axis);
        a = max(a, z_axis * 0.8);
    }
    a *= fade;
    if (a < 0.004) {
        discard;
    }
    out_colour = vec4(c, a);
}
