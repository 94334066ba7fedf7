#version 450
// Coverage of a marker in pixel space: a disc with a dark outline (current time, key dots) or a
// ring (hand cursor).

layout(push_constant) uniform Push {
    vec4 colour;  // rgb, a: opacity
    vec4 point;
    vec4 shape;   // x: radius in pixels, y: outline width in pixels
    uvec4 params; // y: mode (1 disc, 2 ring, 3 dots)
} pc;

layout(location = 0) flat in vec2 v_centre;

layout(location = 0) out vec4 out_colour;

void main() {
    float dist = length(gl_FragCoord.xy - v_centre);
    float radius = pc.shape.x;
    float outline = pc.shape.y;
    vec3 c;
    float cover;
    if (pc.params.y == 2u) {
        cover = clamp(outline * 0.5 + 0.5 - abs(dist - radius), 0.0, 1.0);
        c = pc.colour.rgb;
    } else {
        float outer = radius + outline;
        cover = clamp(outer + 0.5 - dist, 0.0, 1.0);
        float inner = clamp(radius + 0.5 - dist, 0.0, 1.0);
        c = mix(vec3(0.05, 0.05, 0.06), pc.colour.rgb, inner);
    }
    if (cover <= 0.0) {
        discard;
    }
    out_colour = vec4(c, cover * pc.colour.a);
}
