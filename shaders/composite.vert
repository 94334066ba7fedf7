#version 450
// One triangle over the whole target at depth 1 (the clear value): with the test GREATER it
// reaches only pixels drawn since the clear.

void main() {
    int i = int(gl_VertexIndex);
    vec2 p = vec2(float((i << 1) & 2), float(i & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 1.0, 1.0);
}
