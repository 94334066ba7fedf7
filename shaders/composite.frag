#version 450
// The cached paths layer (premultiplied colour and coverage), pixel for pixel.

layout(set = 1, binding = 0) uniform texture2D layer;
layout(set = 1, binding = 1) uniform sampler nearest;

layout(location = 0) out vec4 out_colour;

void main() {
    out_colour = texelFetch(sampler2D(layer, nearest), ivec2(gl_FragCoord.xy), 0);
}
