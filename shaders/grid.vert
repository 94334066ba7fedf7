#version 450
// Ground grid: one large quad on y = 0, expanded from the vertex index.

layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    vec4 eye;
    vec4 light_dir;
    vec4 viewport;
} frame;

layout(location = 0) out vec3 v_world;

void main() {
    const float half_size = 14.0; // where grid.frag has faded the lines out
    int i = int(gl_VertexIndex);
    // Two triangles: (0,1,2) (0,2,3) of the square's corners.
    int c = i < 3 ? i : (i == 3 ? 0 : i - 2);
    float x = (c == 1 || c == 2) ? half_size : -half_size;
    float z = (c >= 2) ? half_size : -half_size;
    vec3 p = vec3(x + frame.eye.x, 0.0, z + frame.eye.z);
    v_world = p;
    gl_Position = frame.clip_from_world * vec4(p, 1.0);
}
