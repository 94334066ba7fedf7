#version 450
// Skinned (or rigid) mesh: linear blend skinning from the joint matrices of this frame; the
// material's UV transform applied to the texture coordinates.

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport;
} frame;

layout(set = 0, binding = 1) readonly buffer Joints {
    mat4 joints[];
} skin;

layout(push_constant) uniform Push {
    mat4 world_from_model;
    vec4 colour;
    uvec4 params; // x: first joint matrix, y: 1 when skinned, z: material flags, w: cutoff bits
    vec4 uv_row0;
    vec4 uv_row1;
} pc;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in uvec4 in_joints;
layout(location = 3) in vec4 in_weights;
layout(location = 4) in vec2 in_uv;
layout(location = 5) in vec4 in_colour;

layout(location = 0) out vec3 v_normal;
layout(location = 1) out vec3 v_world;
layout(location = 2) out vec2 v_uv;
layout(location = 3) out vec4 v_colour;

void main() {
    mat4 model_from_bind = mat4(1.0);
    if (pc.params.y != 0u) {
        uint o = pc.params.x;
        model_from_bind = in_weights.x * skin.joints[o + in_joints.x]
            + in_weights.y * skin.joints[o + in_joints.y]
            + in_weights.z * skin.joints[o + in_joints.z]
            + in_weights.w * skin.joints[o + in_joints.w];
    }
    mat4 world_from_bind = pc.world_from_model * model_from_bind;
    vec4 world = world_from_bind * vec4(in_position, 1.0);
    v_normal = mat3(world_from_bind) * in_normal;
    v_world = world.xyz;
    vec3 uv1 = vec3(in_uv, 1.0);
    v_uv = vec2(dot(pc.uv_row0.xyz, uv1), dot(pc.uv_row1.xyz, uv1));
    v_colour = in_colour;
    gl_Position = frame.clip_from_world * world;
}
