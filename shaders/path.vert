#version 450
// Paths as one triangle strip each: two vertices per point, offset in pixel space along the
// mitred normal of the joint, so consecutive segments share their edges (no overdraw); clipped
// against the near plane. Only the distance across the line and the time are interpolated.
// The points `[x, y, z, t]` come from one vertex buffer bound six times, 8 bytes apart, with a
// stride of 8 bytes (half a point): vertex v (point v / 2) finds the previous, its own and the
// next point in attributes 1, 3, 5 when v is even and 0, 2, 4 when it is odd (pipeline.rs).

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport; // width, height in pixels
} frame;

layout(location = 0) in vec4 prev_odd;
layout(location = 1) in vec4 prev_even;
layout(location = 2) in vec4 here_odd;
layout(location = 3) in vec4 here_even;
layout(location = 4) in vec4 next_odd;
layout(location = 5) in vec4 next_even;

layout(push_constant) uniform Push {
    vec4 colour0;   // rgb at time 0 (faded paths: already mixed towards the background)
    vec4 colour1;   // rgb at the end of the take (likewise)
    vec4 highlight; // rgb of the selected segment (likewise), a: 1 when highlighted
    vec4 times;     // x: 1 / take duration, y: segment start, z: segment end (< 0: open)
    vec4 shape;     // x: half width in pixels
    uvec4 params;   // y: point count, z: 1 draws only the highlighted span (path.frag)
} pc;

// x: distance across the line (pixels, signed), y: time (seconds).
layout(location = 0) noperspective out vec2 v_across_time;

vec2 to_pixels(vec4 clip) {
    return (clip.xy / clip.w * 0.5 + 0.5) * frame.viewport.xy;
}

vec2 perp(vec2 d) {
    return vec2(-d.y, d.x);
}

vec2 dir_or(vec2 d, vec2 fallback) {
    float len = length(d);
    return len > 1e-4 ? d / len : fallback;
}

vec4 clip_of(vec4 point) {
    return frame.clip_from_world * vec4(point.xyz, 1.0);
}

void main() {
    uint vertex = uint(gl_VertexIndex);
    uint i = vertex / 2u;
    bool odd = (vertex % 2u) == 1u;
    float side = odd ? 1.0 : -1.0;
    vec4 here = odd ? here_odd : here_even;
    vec4 prev = odd ? prev_odd : prev_even;
    vec4 next = odd ? next_odd : next_even;
    vec4 c = clip_of(here);
    float t = here.w;
    bool has_prev = i > 0u;
    bool has_next = i + 1u < pc.params.y;
    vec4 cp = has_prev ? clip_of(prev) : c;
    vec4 cn = has_next ? clip_of(next) : c;
    if (c.z < 0.0) {
        // Behind the near plane: slide to where the line to a visible neighbour crosses it.
        if (has_next && cn.z >= 0.0) {
            float s = c.z / (c.z - cn.z);
            c = mix(c, cn, s);
            t = mix(t, next.w, s);
            has_prev = false;
        } else if (has_prev && cp.z >= 0.0) {
            float s = c.z / (c.z - cp.z);
            c = mix(c, cp, s);
            t = mix(t, prev.w, s);
            has_next = false;
        } else {
            v_across_time = vec2(1e6, 0.0);
            gl_Position = vec4(0.0, 0.0, -1.0, 1.0);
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
    // Coverage reaches 0 at half width + 0.5 (path.frag): no pixel farther out is touched.
    float r = pc.shape.x + 0.5;
    float cos_half = max(dot(d, seg), 0.35);
    vec2 p = sc + perp(d) * side * r / cos_half;
    // Flat caps at the ends, extended by the anti-aliasing margin.
    if (!has_prev) {
        p -= seg;
    }
    if (!has_next) {
        p += seg;
    }
    v_across_time = vec2(side * r, t);
    gl_Position = vec4(p / frame.viewport.xy * 2.0 - 1.0, 0.5, 1.0);
}
