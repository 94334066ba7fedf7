#version 450
// Ground grid: anti-aliased lines every metre and every 25 cm, axis lines, faded with distance.
// Drawn first, opaque: the grid's colour is mixed with the background (the clear colour) here.
// Every pixel runs all of it (a CPU device executes both sides of a branch), so it is kept to
// a few multiplications: no divisions but one reciprocal.

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport;
} frame;

layout(push_constant) uniform Push {
    vec4 background; // rgb: the clear colour
} pc;

layout(location = 0) in vec3 v_world;

layout(location = 0) out vec4 out_colour;

void main() {
    vec2 p = v_world.xz;
    // Pixels per metre along x and z (the inverse of the pixel's footprint on the ground).
    vec2 per_metre = 1.0 / max(fwidth(p), vec2(1e-6));
    // Distance to the nearest line in pixels: 1 m lines, 25 cm lines (in quarter metres).
    vec2 g_major = abs(fract(p - 0.5) - 0.5) * per_metre;
    vec2 g_minor = abs(fract(p * 4.0 - 0.5) - 0.5) * (0.25 * per_metre);
    float major = 1.0 - min(min(g_major.x, g_major.y), 1.0);
    float minor = (1.0 - min(min(g_minor.x, g_minor.y), 1.0)) * 0.4;
    float x_axis = 1.0 - min(abs(p.y) * per_metre.y * (1.0 / 1.5), 1.0);
    float z_axis = 1.0 - min(abs(p.x) * per_metre.x * (1.0 / 1.5), 1.0);
    float fade = 1.0 - smoothstep(4.0, 14.0, length(p - frame.eye.xz));
    float a = max(major, minor) * 0.55;
    vec3 c = mix(vec3(0.42, 0.43, 0.45), vec3(0.55, 0.22, 0.22), x_axis);
    a = max(a, x_axis * 0.8);
    c = mix(c, vec3(0.22, 0.45, 0.25), z_axis);
    a = max(a, z_axis * 0.8) * fade;
    a = a < 0.004 ? 0.0 : a;
    out_colour = vec4(mix(pc.background.rgb, c, a), 1.0);
}
