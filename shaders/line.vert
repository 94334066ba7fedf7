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

// A path segment as a quad with mitred joins to its neighbours: consecutive quads share their
// edges, so a dense path is covered once (no overdraw) and blends evenly.
void path_segment(uint seg, uint corner) {
    uint first = pc.params.x;
    uint last = first + pc.params.z - 1u;
    uint ia = first + seg;
    uint ib = ia + 1u;
    vec4 a = path.points[ia];
    vec4 b = path.points[ib];
    vec4 ca = frame.clip_from_world * vec4(a.xyz, 1.0);
    vec4 cb = frame.clip_from_world * vec4(b.xyz, 1.0);
    float ta = a.w;
    float tb = b.w;
    if (ca.z < 0.0 && cb.z < 0.0) {
        cull();
        return;
    }
    bool clipped_a = false;
    bool clipped_b = false;
    if (ca.z < 0.0) {
        float s = ca.z / (ca.z - cb.z);
        ca = mix(ca, cb, s);
        ta = mix(ta, tb, s);
        clipped_a = true;
    } else if (cb.z < 0.0) {
        float s = cb.z / (cb.z - ca.z);
        cb = mix(cb, ca, s);
        tb = mix(tb, ta, s);
        clipped_b = true;
    }
    vec2 sa = to_pixels(ca);
    vec2 sb = to_pixels(cb);
    vec2 d = dir_or(sb - sa, vec2(1.0, 0.0));
    bool at_end = corner == 2u || corner == 4u || corner == 5u;
    float side = (corner == 1u || corner == 2u || corner == 4u) ? 1.0 : -1.0;
    float r = pc.shape.x + 1.0;
    vec2 p = at_end ? sb : sa;
    // The neighbour beyond this end (none at the path's ends or across the near plane).
    bool has_neighbour = at_end ? (ib < last && !clipped_b) : (ia > first && !clipped_a);
    vec2 offset;
    if (has_neighbour) {
        vec4 n = path.points[at_end ? ib + 1u : ia - 1u];
        vec4 cn = frame.clip_from_world * vec4(n.xyz, 1.0);
        if (cn.z < 0.0) {
            has_neighbour = false;
        } else {
            vec2 sn = to_pixels(cn);
            vec2 other = at_end ? dir_or(sn - sb, d) : dir_or(sa - sn, d);
            vec2 tangent = dir_or(d + other, d);
            vec2 miter = perp(tangent);
            float cos_half = max(dot(miter, perp(d)), 0.35);
            offset = miter * side * r / cos_half;
        }
    }
    if (!has_neighbour) {
        // Flat cap, extended by the anti-aliasing margin.
        offset = perp(d) * side * r + d * (at_end ? 1.0 : -1.0);
    }
    p += offset;
    v_a = sa;
    v_b = sb;
    v_t = vec2(ta, tb);
    v_across = side * r;
    v_time = at_end ? tb : ta;
    gl_Position = vec4(p / frame.viewport.xy * 2.0 - 1.0, 0.5, 1.0);
}

void main() {
    uint seg = uint(gl_VertexIndex) / 6u;
    uint corner = uint(gl_VertexIndex) % 6u;
    uint mode = pc.params.y;
    if (mode == 0u) {
        path_segment(seg, corner);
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
