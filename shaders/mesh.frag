#version 450
// Simple lit shading: one directional light, hemisphere ambient and a soft rim.

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport;
} frame;

layout(push_constant) uniform Push {
    mat4 world_from_model;
    vec4 colour;
    uvec4 params;
} pc;

layout(location = 0) in vec3 v_normal;
layout(location = 1) in vec3 v_world;

layout(location = 0) out vec4 out_colour;

void main() {
    float len = length(v_normal);
    vec3 n = len > 1e-6 ? v_normal / len : vec3(0.0, 1.0, 0.0);
    vec3 to_eye = frame.eye.xyz - v_world;
    float eye_len = length(to_eye);
    vec3 v = eye_len > 1e-6 ? to_eye / eye_len : vec3(0.0, 0.0, 1.0);
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    vec3 l = frame.light_dir.xyz;
    float diffuse = max(dot(n, l), 0.0);
    float hemi = 0.5 + 0.5 * n.y;
    float k = 1.0 - max(dot(n, v), 0.0);
    float rim = k * k * k;
    vec3 c = pc.colour.rgb * (0.22 + 0.18 * hemi + 0.65 * diffuse) + vec3(0.12 * rim);
    out_colour = vec4(c, pc.colour.a);
}
