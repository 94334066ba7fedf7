#version 450
// A path's anti-aliased coverage across the line and its colour by time (the selected segment
// highlighted; with params.z = 1 only that span). Colours arrive already mixed towards the background for faded paths.

layout(push_constant) uniform Push {
    vec4 colour0;   // rgb at time 0 (faded paths: already mixed towards the background)
    vec4 colour1;   // rgb at the end of the take (likewise)
    vec4 highlight; // rgb of the selected segment (likewise), a: 1 when highlighted
    vec4 times;     // x: 1 / take duration, y: segment start, z: segment end (< 0: open)
    vec4 shape;     // x: half width in pixels
    uvec4 params;   // y: point count, z: 1 draws only the highlighted span
} pc;

// x: distance across the line (pixels, signed), y: time (seconds).
layout(location = 0) noperspective in vec2 v_across_time;

layout(location = 0) out vec4 out_colour;

void main() {
    float cover = clamp(pc.shape.x + 0.5 - abs(v_across_time.x), 0.0, 1.0);
    float t = v_across_time.y;
    vec3 c = mix(pc.colour0.rgb, pc.colour1.rgb, clamp(t * pc.times.x, 0.0, 1.0));
    if (pc.highlight.a > 0.5 && t >= pc.times.y && (pc.times.z < 0.0 || t <= pc.times.z)) {
        c = pc.highlight.rgb;
    } else if (pc.params.z == 1u) {
        discard; // only the highlighted span is drawn (a contact's span)
    }
    out_colour = vec4(c, cover * pc.colour0.a);
}
