#version 450
// Base colour = factor x texture x vertex colour, then simple lit shading: one directional
// light, hemisphere ambient and a soft rim (none for unlit materials). The renderer writes
// display-referred values, so a texture sample (decoded from sRGB, filtered in linear light)
// is encoded back to sRGB before it multiplies: a texture shows its own colours at full light.
// MASKED (alpha-tested materials) discards below the cutoff; the plain variant never discards,
// so depth can be tested before shading (software rasterisers shade far fewer fragments).
// variant: MASKED

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport;
} frame;

layout(set = 1, binding = 0) uniform texture2D base_texture;
layout(set = 1, binding = 1) uniform sampler base_sampler;

layout(push_constant) uniform Push {
    mat4 world_from_model;
    vec4 colour;
    uvec4 params; // z: flags (1 unlit, 2 mask, 4 flat, 8 blend, 16 textured), w: cutoff bits
    vec4 uv_row0;
    vec4 uv_row1;
} pc;

layout(location = 0) in vec3 v_normal;
layout(location = 1) in vec3 v_world;
layout(location = 2) in vec2 v_uv;
layout(location = 3) in vec4 v_colour;

layout(location = 0) out vec4 out_colour;

vec3 srgb_encode(vec3 c) {
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(max(c, vec3(0.0)), vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, vec3(lessThanEqual(c, vec3(0.0031308))));
}

void main() {
    uint flags = pc.params.z;
    vec4 base = pc.colour;
    if ((flags & 4u) == 0u) {
        base *= v_colour;
        if ((flags & 16u) != 0u) {
            vec4 t = texture(sampler2D(base_texture, base_sampler), v_uv);
            base *= vec4(srgb_encode(t.rgb), t.a);
        }
    }
#ifdef MASKED
    if ((flags & 2u) != 0u && base.a < uintBitsToFloat(pc.params.w)) {
        discard;
    }
#endif
    float alpha = (flags & 8u) != 0u ? base.a : 1.0;
    if ((flags & 1u) != 0u) {
        out_colour = vec4(base.rgb, alpha);
        return;
    }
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
    vec3 c = base.rgb * (0.22 + 0.18 * hemi + 0.65 * diffuse) + vec3(0.12 * rim);
    out_colour = vec4(c, alpha);
}
