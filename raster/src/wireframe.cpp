// The mesh overlays: the edges in one vertex buffer of line segments (world space), the vertex dots
// in another with a colour each, drawn with the frame's camera; a fragment farther than the
// visible surface at its pixel is dropped.
#include "wireframe.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "core/error.h"
#include "gl_program.h"
#include "core/shading.h"
#include "core/texture.h"

namespace gl::detail {
namespace {

constexpr const char* kVertex = R"(#version 330 core
layout(location = 0) in vec3 aPosition; // world space
layout(location = 1) in vec3 aColor;    // display-encoded
uniform mat4 uClipFromWorld;
uniform mat4 uViewFromWorld;
out float vDepth; // view-space distance along the view axis, as the depth layer stores it
out vec3 vColor;
void main() {
    vDepth = -(uViewFromWorld * vec4(aPosition, 1.0)).z;
    vColor = aColor;
    gl_Position = uClipFromWorld * vec4(aPosition, 1.0);
}
)";
// An edge on the visible surface lies at its depth; 1% (plus a little) lets it through where the
// line and the surface are rasterized a hair apart, and still hides edges behind the surface.
constexpr const char* kFragment = R"(#version 330 core
uniform sampler2D uNormalDepth;
in float vDepth;
in vec3 vColor;
out vec4 oColor;
void main() {
    float surface = texelFetch(uNormalDepth, ivec2(gl_FragCoord.xy), 0).w;
    if (surface > 0.0 && vDepth > surface * 1.01 + 1e-4) discard;
    oColor = vec4(vColor, 1.0);
}
)";

// Binds `vao` and `vbo` and fills the buffer with `data` (the caller sets the attributes).
void bindAndFill(GLuint vao, GLuint vbo, const std::vector<glm::vec3>& data, GLenum usage) {
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(data.size() * sizeof(glm::vec3)), data.data(), usage);
}

} // namespace

Wireframe::Wireframe(const core::Scene& scene) {
    program_ = detail::linkProgram(kVertex, kFragment, "the viewer's wireframe program");
    clipLoc_ = glGetUniformLocation(program_, "uClipFromWorld");
    viewLoc_ = glGetUniformLocation(program_, "uViewFromWorld");
    glUseProgram(program_);
    glUniform1i(glGetUniformLocation(program_, "uNormalDepth"), 0);

    std::vector<glm::vec3> lines;
    for (const core::Object& o : scene.objects) {
        std::set<std::pair<uint32_t, uint32_t>> seen; // an edge shared by two triangles is drawn once
        for (const glm::uvec3& t : o.mesh.triangles)
            for (int e = 0; e < 3; ++e) {
                uint32_t a = t[e], b = t[(e + 1) % 3];
                if (!seen.insert({std::min(a, b), std::max(a, b)}).second) continue;
                lines.push_back(o.mesh.positions[a]);
                lines.push_back(o.mesh.positions[b]);
            }
    }
    vertices_ = GLsizei(lines.size());
    glGenVertexArrays(1, &vao_);
    glGenBuffers(1, &vbo_);
    bindAndFill(vao_, vbo_, lines, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
    glBindVertexArray(0);
}

Wireframe::~Wireframe() {
    glDeleteBuffers(1, &dotVbo_);
    glDeleteVertexArrays(1, &dotVao_);
    glDeleteBuffers(1, &vbo_);
    glDeleteVertexArrays(1, &vao_);
    glDeleteProgram(program_);
}

void Wireframe::setDots(const core::Scene& scene, const core::Camera& camera, core::SpecularModel model) {
    std::vector<glm::vec3> data; // position, colour, position, colour, ...
    for (const core::Object& o : scene.objects) {
        const core::Mesh& m = o.mesh;
        std::vector<int> material(m.positions.size(), -1); // a vertex takes its first triangle's material
        for (size_t t = 0; t < m.triangles.size(); ++t)
            for (int e = 0; e < 3; ++e)
                if (material[m.triangles[t][e]] < 0) material[m.triangles[t][e]] = int(m.materials[t]);
        for (size_t v = 0; v < m.positions.size(); ++v) {
            if (material[v] < 0 || v >= m.normals.size()) continue; // a vertex of no triangle
            const core::Material& mat = scene.materials[size_t(material[v])];
            core::SurfacePoint p;
            p.position = m.positions[v];
            p.toEye = glm::normalize(camera.eye - p.position);
            p.normal = core::orientNormal(m.normals[v], m.normals[v], p.toEye, scene.twoSided);
            p.ks = mat.specular;
            p.shininess = mat.shininess;
            glm::vec3 spec = core::shade(scene.lights, model, p).specular; // what Gouraud samples here
            data.push_back(p.position);
            data.push_back({core::linearToSrgb(spec.r), core::linearToSrgb(spec.g), core::linearToSrgb(spec.b)});
        }
    }
    dots_ = GLsizei(data.size() / 2);
    if (dotVao_ == 0) {
        glGenVertexArrays(1, &dotVao_);
        glGenBuffers(1, &dotVbo_);
    }
    bindAndFill(dotVao_, dotVbo_, data, GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 2 * sizeof(glm::vec3), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 2 * sizeof(glm::vec3),
                          reinterpret_cast<const void*>(sizeof(glm::vec3)));
    glBindVertexArray(0);
}

void Wireframe::draw(const core::Camera& camera, GLuint normalDepth, int width, int height, bool lines, bool dots) {
    glm::mat4 viewFromWorld = camera.viewFromWorld();
    glm::mat4 clipFromWorld = camera.clipFromView(float(width) / float(height)) * viewFromWorld; // as the renderer
    glViewport(0, 0, width, height);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(program_);
    glUniformMatrix4fv(clipLoc_, 1, GL_FALSE, &clipFromWorld[0][0]);
    glUniformMatrix4fv(viewLoc_, 1, GL_FALSE, &viewFromWorld[0][0]);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, normalDepth);
    if (lines) {
        glBindVertexArray(vao_);
        glVertexAttrib3f(1, 1.0f, 0.85f, 0.0f); // the lines' colour: the attribute array is off
        glDrawArrays(GL_LINES, 0, vertices_);
    }
    if (dots && dots_ > 0) {
        glBindVertexArray(dotVao_);
        glPointSize(3.0f);
        glDrawArrays(GL_POINTS, 0, dots_);
    }
    glBindVertexArray(0);
}

} // namespace gl::detail
