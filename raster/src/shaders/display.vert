// The viewer's full-screen triangle (no vertex buffer: positions from gl_VertexID).
out vec2 vScreen; // [0, 1]^2, (0, 0) bottom-left

void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vScreen = p;
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
