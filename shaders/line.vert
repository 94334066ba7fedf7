#version 450
// Thick screen-space lines and discs: every segment of a polyline becomes a quad with mitred
// joins, every marker a square around its disc; the fragment shader computes the coverage.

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

layout(location = 3) out float v_across;
layout(location = 4) out float v_time;

vec2 perp(vec2 d) {
    return vec2(-d.y, d.x);
}

vec2 dir_or(vec2 d, vec2 fallback) {
    float len = length(d);
    return len > 1e-4 ? d / len : fallback;
}

void cull() {
    v_a = vec2(-1e6);
    v_b = vec2(-1e6);
    v_t = vec2(0.0);
    v_across = 1e6;
    v_time = 0.0;
    gl_Position = vec4(0.0, 0.0, -1.0, 1.0);
}

// A path as one triangle strip: two vertices per point, offset along the mitred normal of the
// joint, so consecutive segments share their edges (no overdraw) and each point is shaded once
// per side.
vec4 clip_of(uint i) {
    return frame.clip_from_world * vec4(path.points[i].xyz, 1.0);
}

void path_strip(uint vertex) {
    uint first = pc.params.x;
    uint last = first + pc.params.z - 1u;
    uint i = first + vertex / 2u;
    float side = (vertex % 2u) == 0u ? -1.0 : 1.0;
    vec4 c = clip_of(i);
    float t = path.points[i].w;
    bool has_prev = i > first;
    bool has_next = i < last;
    vec4 cp = has_prev ? clip_of(i - 1u) : c;
    vec4 cn = has_next ? clip_of(i + 1u) : c;
    if (c.z < 0.0) {
        // Behind the near plane: slide to where the line to a visible neighbour crosses it.
        if (has_next && cn.z >= 0.0) {
            float s = c.z / (c.z - cn.z);
            c = mix(c, cn, s);
            t = mix(t, path.points[i + 1u].w, s);
            has_prev = false;
        } else if (has_prev && cp.z >= 0.0) {
            float s = c.z / (c.z - cp.z);
            c = mix(c, cp, s);
            t = mix(t, path.points[i - 1u].w, s);
            has_next = false;
        } else {
            cull();
            return;
        }
    }
    has_prev = has_prev && cp.z >= 0.0;
    has_next = has_next && cn.z >= 0.0;
    vec2 sc = to_pixels(c);
    vec2 d_in = has_prev ? dir_or(sc - to_pixels(cp), vec2(0.0)) : vec2(0.0);
    vec2 d_out = has_next ? dir_or(to_pixels(cn) - sc, vec2(0.0)) : vec2(0.0);
    vec2 d = dir_or(d_in + d_out, length(d_out) > 0.0 ? d_out : (length(d_in) > 0.0 ? d_in : vec2(1.0, 0.0)));
    vec2 seg = length(d_out) > 0.0 ? d_out : (length(d_in) > 0.0 ? d_in : d);
    float r = pc.shape.x + 1.0;
    float cos_half = max(dot(d, seg), 0.35);
    vec2 p = sc + perp(d) * side * r / cos_half;
    // Flat caps at the ends, extended by the anti-aliasing margin.
    if (!has_prev) {
        p -= seg;
    }
    if (!has_next) {
        p += seg;
    }
    v_a = sc;
    v_b = sc;
    v_t = vec2(t);
    v_across = side * r;
    v_time = t;
    gl_Position = vec4(p / frame.viewport.xy * 2.0 - 1.0, 0.5, 1.0);
}

void main() {
    uint seg = uint(gl_VertexIndex) / 6u;
    uint corner = uint(gl_VertexIndex) % 6u;
    uint mode = pc.params.y;
    if (mode == 0u) {
        path_strip(uint(gl_VertexIndex));
        return;
    }
    vec4 a;
    if (mode == 3u) {
        a = path.points[pc.params.x + seg];
    } else {
        a = vec4(pc.point.xyz, 0.0);
    }
    vec4 ca = frame.clip_from_world * vec4(a.xyz, 1.0);
    if (ca.z < 0.0) {
        cull();
        return;
    }
    // Markers: a square around the disc.
    vec2 sa = to_pixels(ca);
    if (mode == 3u && seg > 0u) {
        // Key dots closer than a few pixels to the previous key would hide the path: skip them.
        vec4 cp = frame.clip_from_world * vec4(path.points[pc.params.x + seg - 1u].xyz, 1.0);
        if (cp.z >= 0.0 && length(to_pixels(cp) - sa) < 3.0 * (pc.shape.x + 1.0)) {
            cull();
            return;
        }
    }
    float r = pc.shape.x + pc.shape.y + 1.5;
    bool right = corner == 1u || corner == 2u || corner == 4u;
    bool up = corner == 2u || corner == 4u || corner == 5u;
    vec2 p = sa + vec2(right ? r : -r, up ? r : -r);
    v_a = sa;
    v_b = sa;
    v_t = vec2(a.w);
    v_across = 0.0;
    v_time = a.w;
    gl_Position = vec4(p / frame.viewport.xy * 2.0 - 1.0, 0.5, 1.0);
}
