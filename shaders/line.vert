#version 450
// Markers in pixel space: every marker (current-time disc, hand ring, key dot) becomes a square
// around its disc; the fragment shader computes the coverage.

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport; // width, height in pixels
} frame;

layout(set = 0, binding = 2) readonly buffer Points {
    vec4 points[]; // xyz: world position, w: time in seconds
} path;

layout(push_constant) uniform Push {
    vec4 colour;  // rgb, a: opacity
    vec4 point;   // marker position (modes 1 and 2)
    vec4 shape;   // x: radius in pixels, y: outline width in pixels
    uvec4 params; // x: first key (mode 3), y: mode (1 disc, 2 ring, 3 dots)
} pc;

layout(location = 0) flat out vec2 v_centre;

vec2 to_pixels(vec4 clip) {
    return (clip.xy / clip.w * 0.5 + 0.5) * frame.viewport.xy;
}

void cull() {
    v_centre = vec2(-1e6);
    gl_Position = vec4(0.0, 0.0, -1.0, 1.0);
}

void main() {
    uint marker = uint(gl_VertexIndex) / 6u;
    uint corner = uint(gl_VertexIndex) % 6u;
    uint mode = pc.params.y;
    vec4 a;
    if (mode == 3u) {
        a = path.points[pc.params.x + marker];
    } else {
        a = vec4(pc.point.xyz, 0.0);
    }
    vec4 ca = frame.clip_from_world * vec4(a.xyz, 1.0);
    if (ca.z < 0.0) {
        cull();
        return;
    }
    vec2 sa = to_pixels(ca);
    if (mode == 3u && marker > 0u) {
        // Key dots closer than a few pixels to the previous key would hide the path: skip them.
        vec4 cp = frame.clip_from_world * vec4(path.points[pc.params.x + marker - 1u].xyz, 1.0);
        if (cp.z >= 0.0 && length(to_pixels(cp) - sa) < 3.0 * (pc.shape.x + 1.0)) {
            cull();
            return;
        }
    }
    float r = pc.shape.x + pc.shape.y + 1.5;
    bool right = corner == 1u || corner == 2u || corner == 4u;
    bool up = corner == 2u || corner == 4u || corner == 5u;
    vec2 p = sa + vec2(right ? r : -r, up ? r : -r);
    v_centre = sa;
    gl_Position = vec4(p / frame.viewport.xy * 2.0 - 1.0, 0.5, 1.0);
}
