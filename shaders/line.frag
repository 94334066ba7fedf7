#version 450
// Coverage of a path segment (across the line) or a disc / ring (marker) in pixel space;
// paths are coloured by time.

layout(push_constant) uniform Push {
    vec4 colour0;
    vec4 colour1;
    vec4 highlight;
    vec4 point;
    vec4 times;
    vec4 shape;
    uvec4 params;
} pc;

layout(location = 0) flat in vec2 v_a;
layout(location = 1) flat in vec2 v_b;
layout(location = 2) flat in vec2 v_t;
layout(location = 3) in float v_across;
layout(location = 4) in float v_time;

layout(location = 0) out vec4 out_colour;

void main() {
    vec2 pa = gl_FragCoord.xy - v_a;
    vec2 ba = v_b - v_a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-6), 0.0, 1.0);
    float dist = length(pa - ba * h);
    float radius = pc.shape.x;
    float outline = pc.shape.y;
    uint mode = pc.params.y;
    vec3 c;
    float cover;
    if (mode == 2u) {
        cover = clamp(outline * 0.5 + 0.5 - abs(dist - radius), 0.0, 1.0);
        c = pc.colour0.rgb;
    } else if (mode == 0u) {
        // Distance across the line, interpolated from the quad's edges.
        cover = clamp(radius + 0.5 - abs(v_across), 0.0, 1.0);
        float t = v_time;
        float s = pc.times.x > 0.0 ? clamp(t / pc.times.x, 0.0, 1.0) : 0.0;
        c = mix(pc.colour0.rgb, pc.colour1.rgb, s);
        bool open_end = pc.times.z < 0.0;
        if (pc.highlight.a > 0.5 && t >= pc.times.y && (open_end || t <= pc.times.z)) {
            c = pc.highlight.rgb;
        }
    } else {
        float outer = radius + outline;
        cover = clamp(outer + 0.5 - dist, 0.0, 1.0);
        float inner = clamp(radius + 0.5 - dist, 0.0, 1.0);
        c = mix(vec3(0.05, 0.05, 0.06), pc.colour0.rgb, inner);
    }
    if (cover <= 0.0) {
        discard;
    }
    // Faded paths: mixed towards the fade colour (kept in `point.rgb` for paths) rather than
    // made transparent, so overlapping segments do not darken.
    if (mode == 0u) {
        c = mix(c, pc.point.rgb, pc.colour1.a);
    }
    out_colour = vec4(c, cover * pc.colour0.a);
}
