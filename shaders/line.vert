#version 450
// Thick screen-space lines and discs: every segment of a polyline (or every marker) becomes a
// quad around a capsule in pixel space; the fragment shader computes the exact coverage.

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
    vec4 colour0;   // rgb at time 0, a: opacity
    vec4 colour1;   // rgb at the end of the take; a: fade towards `fade`
    vec4 highlight; // rgb of the selected segment, a: 1 when a segment is selected
    vec4 point;     // marker position (modes 1 and 2)
    vec4 times;     // x: take duration, y: segment start, z: segment end (< 0: open)
    vec4 shape;     // x: half width in pixels, y: outline width in pixels
    uvec4 params;   // x: first point, y: mode (0 path, 1 disc, 2 ring, 3 dots), z: point count
} pc;

layout(location = 0) flat out vec2 v_a;
layout(location = 1) flat out vec2 v_b;
layout(location = 2) flat out vec2 v_t;

vec2 to_pixels(vec4 clip) {
    return (clip.xy / clip.w * 0.5 + 0.5) * frame.viewport.xy;
}

void main() {
    uint seg = uint(gl_VertexIndex) / 6u;
    uint corner = uint(gl_VertexIndex) % 6u;
    uint mode = pc.params.y;
    vec4 a;
    vec4 b;
    if (mode == 1u || mode == 2u) {
        a = vec4(pc.point.xyz, 0.0);
        b = a;
    } else if (mode == 3u) {
        a = path.points[pc.params.x + seg];
        b = a;
    } else {
        a = path.points[pc.params.x + seg];
        b = path.points[pc.params.x + seg + 1u];
    }
    vec4 ca = frame.clip_from_world * vec4(a.xyz, 1.0);
    vec4 cb = frame.clip_from_world * vec4(b.xyz, 1.0);
    float ta = a.w;
    float tb = b.w;
    // Clip against the near plane (z = 0 in Vulkan clip space) so nothing crosses w = 0.
    if (ca.z < 0.0 && cb.z < 0.0) {
        v_a = vec2(-1e6);
        v_b = vec2(-1e6);
        v_t = vec2(0.0);
        gl_Position = vec4(0.0, 0.0, -1.0, 1.0);
        return;
    }
    if (ca.z < 0.0) {
        float s = ca.z / (ca.z - cb.z);
        ca = mix(ca, cb, s);
        ta = mix(ta, tb, s);
    } else if (cb.z < 0.0) {
        float s = cb.z / (cb.z - ca.z);
        cb = mix(cb, ca, s);
        tb = mix(tb, ta, s);
    }
    vec2 sa = to_pixels(ca);
    vec2 sb = to_pixels(cb);
    vec2 d = sb - sa;
    float len = length(d);
    vec2 dir = len > 1e-4 ? d / len : vec2(1.0, 0.0);
    vec2 nrm = vec2(-dir.y, dir.x);
    float r = pc.shape.x + pc.shape.y + 1.5;
    bool at_end = corner == 2u || corner == 4u || corner == 5u;
    float side = (corner == 1u || corner == 2u || corner == 4u) ? 1.0 : -1.0;
    vec2 p = at_end ? sb + dir * r : sa - dir * r;
    p += nrm * side * r;
    v_a = sa;
    v_b = sb;
    v_t = vec2(ta, tb);
    gl_Position = vec4(p / frame.viewport.xy * 2.0 - 1.0, 0.0, 1.0);
}
