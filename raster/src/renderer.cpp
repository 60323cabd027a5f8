// The scene on the GPU: one vertex array per object (and an unindexed one for flat shading), one
// draw per object and material, the lights in a buffer texture, the AOVs in float render targets.
#include <epoxy/gl.h>

#include "gl/renderer.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <numeric>
#include <regex>
#include <string>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include <unistd.h>

#include "core/error.h"
#include "gl_program.h"
#include "shader_sources.h"

namespace gl {
namespace {

constexpr int kLayerCount = 8;
constexpr int kLightTexels = 6; // as kLightTexels in shading.glsl

// Texture units, fixed for the surface programs.
constexpr int kUnitLights = 0;
constexpr int kUnitTexture = 1;

struct LayerFormat {
    GLenum internal;
    GLenum format;
    GLenum type;
    int channels;
    int bytes; // per pixel and sample
};
// Attachment order = gl::Layer = the fragment outputs' locations in surface.frag.
constexpr std::array<LayerFormat, kLayerCount> kLayerFormats = {{
    {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16},          // color
    {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16},          // ambient
    {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16},          // diffuse
    {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16},          // specular
    {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16},          // emission
    {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16},          // normal xyz, depth w
    {GL_RG32F, GL_RG, GL_FLOAT, 2, 8},               // uv
    {GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, 1, 4}, // object id
}};
constexpr int kDepthBytes = 4;
constexpr std::array<const char*, kLayerCount> kLayerNames = {"color", "ambient", "diffuse", "specular",
                                                              "emission", "normal and depth", "uv", "object id"}; // GL_DEPTH_COMPONENT32F

std::string gibibytes(double bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / double(1u << 30));
    return buf;
}

GLint glInteger(GLenum name) {
    GLint v = 0;
    glGetIntegerv(name, &v);
    return v;
}

// A user shader's compile log as one line "FILE:LINE: message", from the forms drivers print:
// "S:LINE(COL): error: ..." (Mesa) or "S(LINE) : error ..." (others); anything else is quoted
// whole. The user's text starts at line kUserLine + 1 of the compiled source (`#line` below), so a line
// number past kUserLine is the user's whatever source-string number the compiler reports (Mesa
// reports 0 for errors found after parsing, 1 for syntax errors), and the first such error is
// named as FILE:LINE.
constexpr long kUserLine = 1000000;

[[noreturn]] void failUserShader(const UserShader& user, const std::string& log) {
    static const std::regex mesa(R"((?:^|\s)\d+:(\d+)\(\d+\): ((?:error|ERROR)[^\n]*?)(?=\s+\d+:\d+\(|$))");
    static const std::regex other(R"((?:^|\s)\d+\((\d+)\) ?: ((?:error|ERROR)[^\n]*?)(?=\s+\d+\(\d+\) ?:|$))");
    for (const std::regex* form : {&mesa, &other}) {
        for (auto it = std::sregex_iterator(log.begin(), log.end(), *form); it != std::sregex_iterator(); ++it) {
            const long line = std::atol((*it)[1].str().c_str());
            if (line <= kUserLine) continue; // in our interface: reported whole below
            std::string what = (*it)[2].str();
            while (!what.empty() && what.back() == ' ') what.pop_back();
            core::fail(user.name + ":" + std::to_string(line - kUserLine) + ": " + what);
        }
    }
    core::fail(user.name + ": the shader does not compile with our interface (docs/external.md): " + log);
}

GLuint compileUserStage(GLenum stage, const std::string& source, const UserShader& user) {
    std::string log;
    if (GLuint shader = detail::tryCompile(stage, source, log)) return shader;
    failUserShader(user, log);
}

// "#version 330 core", the mode define, then the shading model (for both stages), then the stage;
// with a user shader, the stage that lights (the vertex stage in gouraud, else the fragment stage)
// ends with our interface and the user's text.
GLuint buildProgram(const std::string& defines, const char* vertexFile, const char* fragmentFile,
                    bool withShading, const UserShader* user = nullptr) {
    auto source = [&](const char* file, bool withUser) {
        std::string text = "#version 330 core\n" + defines;
        if (withUser) text += "#define USER_SHADER 1\n";
        if (withShading) text += std::string(detail::shaderSource("shading.glsl")) + "\n";
        if (withUser) text += std::string(detail::shaderSource("user_interface.glsl")) + "\n";
        text += std::string(detail::shaderSource(file));
        if (withUser) text += "\n#line " + std::to_string(kUserLine + 1) + " 1\n" + user->source + "\n";
        return text;
    };
    const bool perVertex = defines.find("MODE_GOURAUD") != std::string::npos;
    const UserShader* vsUser = user && perVertex ? user : nullptr;
    const UserShader* fsUser = user && !perVertex ? user : nullptr;
    GLuint vs = vsUser ? compileUserStage(GL_VERTEX_SHADER, source(vertexFile, true), *vsUser)
                       : detail::compileShader(GL_VERTEX_SHADER, source(vertexFile, false), std::string("shader ") + vertexFile);
    GLuint fs = fsUser ? compileUserStage(GL_FRAGMENT_SHADER, source(fragmentFile, true), *fsUser)
                       : detail::compileShader(GL_FRAGMENT_SHADER, source(fragmentFile, false), std::string("shader ") + fragmentFile);
    std::string log;
    GLuint program = detail::tryLink(vs, fs, log);
    if (!program) {
        if (user) core::fail(user->name + ": the shader does not link (is userShade defined as docs/external.md shows?): " + log);
        core::failEnvironment(std::string("the GL driver could not link ") + vertexFile + " + " +
                              fragmentFile + ": " + log);
    }
    return program;
}

GLenum glWrap(core::Wrap w) {
    switch (w) {
    case core::Wrap::Repeat: return GL_REPEAT;
    case core::Wrap::MirroredRepeat: return GL_MIRRORED_REPEAT;
    case core::Wrap::ClampToEdge: return GL_CLAMP_TO_EDGE;
    case core::Wrap::ClampToBorder: return GL_CLAMP_TO_BORDER;
    }
    return GL_REPEAT;
}

GLenum glFilter(core::Filter f) {
    switch (f) {
    case core::Filter::Nearest: return GL_NEAREST;
    case core::Filter::Linear: return GL_LINEAR;
    case core::Filter::NearestMipmapNearest: return GL_NEAREST_MIPMAP_NEAREST;
    case core::Filter::LinearMipmapNearest: return GL_LINEAR_MIPMAP_NEAREST;
    case core::Filter::NearestMipmapLinear: return GL_NEAREST_MIPMAP_LINEAR;
    case core::Filter::LinearMipmapLinear: return GL_LINEAR_MIPMAP_LINEAR;
    }
    return GL_LINEAR;
}

float lightTypeCode(core::LightType t) {
    switch (t) {
    case core::LightType::Ambient: return 0;
    case core::LightType::Point: return 1;
    case core::LightType::Spot: return 2;
    case core::LightType::Distant: return 3;
    }
    return 0;
}

// The uniforms of one surface program, looked up once.
struct SurfaceProgram {
    GLuint id = 0;
    GLint clipFromWorld, viewFromWorld, eye, twoSided, specularModel, lightCount;
    GLint ka, kd, ks, ke, shininess, hasTexture, objectId;

    void init(GLuint program) {
        id = program;
        auto loc = [&](const char* name) { return glGetUniformLocation(program, name); };
        clipFromWorld = loc("uClipFromWorld");
        viewFromWorld = loc("uViewFromWorld");
        eye = loc("uEye");
        twoSided = loc("uTwoSided");
        specularModel = loc("uSpecularModel");
        lightCount = loc("uLightCount");
        ka = loc("uKa");
        kd = loc("uKd");
        ks = loc("uKs");
        ke = loc("uKe");
        shininess = loc("uShininess");
        hasTexture = loc("uHasTexture");
        objectId = loc("uObjectId");
        glUseProgram(program);
        glUniform1i(loc("uLights"), kUnitLights);
        glUniform1i(loc("uTexture"), kUnitTexture);
    }
};

// One glDrawElements: the triangles of one object that share one material.
struct Draw {
    size_t object = 0;
    int material = -1;       // -1: the default material
    GLsizei indexCount = 0;
    size_t indexOffset = 0;  // bytes into the object's index buffer
    GLint firstVertex = 0;   // the same triangles in the object's unindexed (flat) arrays
};

struct ObjectBuffers {
    GLuint vao = 0;
    std::array<GLuint, 4> buffers{}; // positions, normals, uvs, indices
    std::vector<uint32_t> order;     // triangles in draw order (empty: as in the mesh)
    // Flat shading, made on its first draw: three vertices per triangle in draw order, each with
    // the triangle's face normal (a flat varying; gl_PrimitiveID is not used, see surface.frag).
    GLuint flatVao = 0;
    std::array<GLuint, 3> flatBuffers{}; // positions, uvs, face normals
};

} // namespace

struct SceneRenderer::Impl {
    const core::Scene& scene;
    int width = 0, height = 0, msaa = 1;
    std::array<SurfaceProgram, 3> programs; // flat, gouraud, phong
    std::vector<ObjectBuffers> objects;
    std::vector<Draw> draws;
    std::vector<GLuint> textures;
    GLuint whiteTexture = 0;
    GLuint lightBuffer = 0, lightTexture = 0;
    // Resolved single-sample targets (textures, so the viewer can show them) and, with MSAA,
    // the multisampled renderbuffers drawn into.
    GLuint fbo = 0, depth = 0;
    std::array<GLuint, kLayerCount> layers{};
    GLuint msFbo = 0, msDepth = 0;
    std::array<GLuint, kLayerCount> msLayers{};

    explicit Impl(const core::Scene& s) : scene(s) {}
    std::string userShader; // the --shader file's name, "" for ours

    void uploadMeshes() {
        objects.resize(scene.objects.size());
        for (size_t o = 0; o < scene.objects.size(); ++o) {
            const core::Mesh& mesh = scene.objects[o].mesh;
            ObjectBuffers& ob = objects[o];
            size_t nv = mesh.vertexCount(), nt = mesh.triangleCount();
            if (nt == 0) continue;
            SD_CHECK(mesh.normals.size() == nv);
            SD_CHECK(mesh.uvs.empty() || mesh.uvs.size() == nv);
            glGenVertexArrays(1, &ob.vao);
            glBindVertexArray(ob.vao);
            glGenBuffers(4, ob.buffers.data());
            // core's world-space arrays as they are: tightly packed vec3/vec2, no copies.
            glBindBuffer(GL_ARRAY_BUFFER, ob.buffers[0]);
            glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(nv * sizeof(glm::vec3)), mesh.positions.data(), GL_STATIC_DRAW);
            glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
            glEnableVertexAttribArray(0);
            glBindBuffer(GL_ARRAY_BUFFER, ob.buffers[1]);
            glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(nv * sizeof(glm::vec3)), mesh.normals.data(), GL_STATIC_DRAW);
            glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
            glEnableVertexAttribArray(1);
            if (!mesh.uvs.empty()) {
                glBindBuffer(GL_ARRAY_BUFFER, ob.buffers[2]);
                glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(nv * sizeof(glm::vec2)), mesh.uvs.data(), GL_STATIC_DRAW);
                glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(glm::vec2), nullptr);
                glEnableVertexAttribArray(2);
            } else {
                glDisableVertexAttribArray(2);
                glVertexAttrib2f(2, 0.0f, 0.0f); // a mesh without texture coordinates: uv (0, 0)
            }

            // Group triangles by material (one uniform material per draw, so Gouraud shades each
            // vertex with its triangle's material). Most objects have one: their index array goes
            // up as it is.
            auto materialOf = [&](size_t t) {
                return mesh.materials.size() == nt ? int(mesh.materials[t]) : scene.objects[o].material;
            };
            std::vector<uint32_t> order(nt);
            std::iota(order.begin(), order.end(), 0u);
            std::stable_sort(order.begin(), order.end(),
                             [&](uint32_t a, uint32_t b) { return materialOf(a) < materialOf(b); });
            bool identity = materialOf(order.front()) == materialOf(order.back());
            std::vector<glm::uvec3> sorted;
            if (!identity) {
                sorted.reserve(nt);
                for (uint32_t t : order) sorted.push_back(mesh.triangles[t]);
            }
            const glm::uvec3* indices = identity ? mesh.triangles.data() : sorted.data();
            if (!identity) ob.order = order;
            for (const glm::uvec3& tri : identity ? mesh.triangles : sorted)
                SD_CHECK(tri.x < nv && tri.y < nv && tri.z < nv);
            glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ob.buffers[3]);
            glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(nt * sizeof(glm::uvec3)), indices, GL_STATIC_DRAW);

            for (size_t i = 0; i < nt;) {
                int m = materialOf(order[i]);
                size_t j = i;
                while (j < nt && materialOf(order[j]) == m) ++j;
                Draw d;
                d.object = o;
                d.material = (m >= 0 && size_t(m) < scene.materials.size()) ? m : -1;
                d.indexCount = GLsizei(3 * (j - i));
                d.indexOffset = i * sizeof(glm::uvec3);
                d.firstVertex = GLint(3 * i);
                draws.push_back(d);
                i = j;
            }
        }
        glBindVertexArray(0);
    }

    // The unindexed arrays of flat shading for every object (once): each triangle's three
    // vertices in draw order with its unit face normal as a fourth attribute.
    void uploadFlatMeshes() {
        for (size_t o = 0; o < scene.objects.size(); ++o) {
            const core::Mesh& mesh = scene.objects[o].mesh;
            ObjectBuffers& ob = objects[o];
            size_t nt = mesh.triangleCount();
            if (nt == 0 || ob.flatVao) continue;
            std::vector<glm::vec3> positions, faceNormals;
            std::vector<glm::vec2> uvs;
            positions.reserve(3 * nt);
            faceNormals.reserve(3 * nt);
            if (!mesh.uvs.empty()) uvs.reserve(3 * nt);
            for (size_t k = 0; k < nt; ++k) {
                uint32_t t = ob.order.empty() ? uint32_t(k) : ob.order[k];
                const glm::uvec3& tri = mesh.triangles[t];
                glm::vec3 n;
                if (mesh.faceNormals.size() == nt) {
                    n = mesh.faceNormals[t];
                } else { // a mesh built without core::computeFaceNormals: the same formula
                    glm::vec3 c = glm::cross(mesh.positions[tri.y] - mesh.positions[tri.x],
                                             mesh.positions[tri.z] - mesh.positions[tri.x]);
                    float len = glm::length(c);
                    n = len > 0 ? c / len : glm::vec3(0);
                }
                for (uint32_t v : {tri.x, tri.y, tri.z}) {
                    positions.push_back(mesh.positions[v]);
                    faceNormals.push_back(n);
                    if (!mesh.uvs.empty()) uvs.push_back(mesh.uvs[v]);
                }
            }
            glGenVertexArrays(1, &ob.flatVao);
            glBindVertexArray(ob.flatVao);
            glGenBuffers(3, ob.flatBuffers.data());
            glBindBuffer(GL_ARRAY_BUFFER, ob.flatBuffers[0]);
            glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(positions.size() * sizeof(glm::vec3)), positions.data(),
                         GL_STATIC_DRAW);
            glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
            glEnableVertexAttribArray(0);
            glDisableVertexAttribArray(1); // vertex normals: unused by flat shading
            if (!uvs.empty()) {
                glBindBuffer(GL_ARRAY_BUFFER, ob.flatBuffers[1]);
                glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(uvs.size() * sizeof(glm::vec2)), uvs.data(), GL_STATIC_DRAW);
                glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(glm::vec2), nullptr);
                glEnableVertexAttribArray(2);
            } else {
                glDisableVertexAttribArray(2); // uv (0, 0), the current value set in uploadMeshes
            }
            glBindBuffer(GL_ARRAY_BUFFER, ob.flatBuffers[2]);
            glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(faceNormals.size() * sizeof(glm::vec3)), faceNormals.data(),
                         GL_STATIC_DRAW);
            glVertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
            glEnableVertexAttribArray(3);
        }
        glBindVertexArray(0);
    }

    void uploadLights() {
        std::vector<glm::vec4> texels;
        texels.reserve(scene.lights.size() * kLightTexels);
        for (const core::Light& l : scene.lights) {
            glm::vec3 first = l.type == core::LightType::Ambient ? l.color : l.diffuse;
            texels.emplace_back(lightTypeCode(l.type), l.cosInner, l.cosOuter, l.exponent);
            texels.emplace_back(l.position, 0.0f);
            texels.emplace_back(l.direction, 0.0f);
            texels.emplace_back(first, 0.0f);
            texels.emplace_back(l.specular, 0.0f);
            texels.emplace_back(l.attenuation, 0.0f);
        }
        GLint maxTexels = glInteger(GL_MAX_TEXTURE_BUFFER_SIZE);
        if (texels.size() > size_t(maxTexels))
            core::fail("the scene has " + std::to_string(scene.lights.size()) +
                       " lights; this GL implementation holds at most " + std::to_string(maxTexels / kLightTexels) +
                       " (GL_MAX_TEXTURE_BUFFER_SIZE / 6)");
        if (texels.empty()) texels.resize(kLightTexels, glm::vec4(0)); // a buffer texture needs storage
        glGenBuffers(1, &lightBuffer);
        glBindBuffer(GL_TEXTURE_BUFFER, lightBuffer);
        glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(texels.size() * sizeof(glm::vec4)), texels.data(), GL_STATIC_DRAW);
        glGenTextures(1, &lightTexture);
        glBindTexture(GL_TEXTURE_BUFFER, lightTexture);
        glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, lightBuffer);
    }

    void uploadTextures() {
        GLint maxSize = glInteger(GL_MAX_TEXTURE_SIZE);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        for (const core::Texture& tex : scene.textures) {
            if (tex.width > maxSize || tex.height > maxSize)
                core::fail("texture '" + tex.name + "' is " + std::to_string(tex.width) + "x" +
                           std::to_string(tex.height) + "; this GL implementation takes at most " +
                           std::to_string(maxSize) + " texels a side (GL_MAX_TEXTURE_SIZE)");
            SD_CHECK(tex.texels.size() == size_t(tex.width) * size_t(tex.height));
            GLuint id = 0;
            glGenTextures(1, &id);
            glBindTexture(GL_TEXTURE_2D, id);
            // core's linear float texels as they are, bottom row first as glTexImage2D takes them,
            // and core's mip chain level by level (never glGenerateMipmap: its filter is the driver's).
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, tex.width, tex.height, 0, GL_RGBA, GL_FLOAT,
                         tex.texels.data());
            const bool mipmapped = core::isMipmapped(tex.minFilter);
            SD_CHECK(!mipmapped || tex.mips.size() == size_t(core::mipLevelCount(tex.width, tex.height) - 1));
            for (size_t d = 0; mipmapped && d < tex.mips.size(); ++d) {
                const core::MipLevel& m = tex.mips[d];
                glTexImage2D(GL_TEXTURE_2D, GLint(d + 1), GL_RGBA32F, m.width, m.height, 0, GL_RGBA, GL_FLOAT,
                             m.texels.data());
            }
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
            // Complete with level 0 alone, or with the whole chain.
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, mipmapped ? GLint(tex.mips.size()) : 0);
            if (tex.maxAnisotropy > 1.0f) {
                if (!epoxy_has_gl_extension("GL_EXT_texture_filter_anisotropic") &&
                    !epoxy_has_gl_extension("GL_ARB_texture_filter_anisotropic"))
                    core::fail("texture '" + tex.name + "' asks for max_anisotropy " + std::to_string(tex.maxAnisotropy) +
                               "; this GL implementation has no anisotropic filtering (GL_EXT_texture_filter_anisotropic)");
                glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT, tex.maxAnisotropy);
            }
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GLint(glWrap(tex.wrapS)));
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GLint(glWrap(tex.wrapT)));
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GLint(glFilter(tex.minFilter)));
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GLint(glFilter(tex.magFilter)));
            glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, glm::value_ptr(tex.borderColor));
            textures.push_back(id);
        }
        // Bound for untextured draws so the sampler always has a complete texture.
        const float white[4] = {1, 1, 1, 1};
        glGenTextures(1, &whiteTexture);
        glBindTexture(GL_TEXTURE_2D, whiteTexture);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, 1, 1, 0, GL_RGBA, GL_FLOAT, white);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }

    void releaseTargets() {
        if (fbo) glDeleteFramebuffers(1, &fbo);
        if (msFbo) glDeleteFramebuffers(1, &msFbo);
        glDeleteTextures(kLayerCount, layers.data());
        glDeleteRenderbuffers(kLayerCount, msLayers.data());
        if (depth) glDeleteRenderbuffers(1, &depth);
        if (msDepth) glDeleteRenderbuffers(1, &msDepth);
        fbo = msFbo = depth = msDepth = 0;
        layers.fill(0);
        msLayers.fill(0);
    }

    static void checkComplete(const char* what) {
        GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "the GL driver cannot render into the %s float targets (status 0x%04X)",
                          what, unsigned(status));
            core::failEnvironment(buf);
        }
    }

    // After one render-target allocation: GL_OUT_OF_MEMORY (or any other error) is exit 3 naming
    // the size, instead of the "incomplete framebuffer" it would otherwise turn into.
    void checkAllocation(const char* what, int samples) const {
        GLenum e = glGetError();
        if (e == GL_NO_ERROR) return;
        double total = double(kDepthBytes);
        for (const LayerFormat& f : kLayerFormats) total += f.bytes;
        total *= double(width) * double(height) * double(std::max(samples, 1));
        char code[48];
        std::snprintf(code, sizeof code, e == GL_OUT_OF_MEMORY ? "GL_OUT_OF_MEMORY" : "GL error 0x%04X", unsigned(e));
        // Built by appending (GCC 12's -Wrestrict misfires on a chain of temporaries here).
        std::string msg = "the GL driver cannot allocate the ";
        msg.append(std::to_string(width)).append("x").append(std::to_string(height));
        if (samples > 1) msg.append(" ").append(std::to_string(samples)).append("-sample");
        msg.append(" render targets (").append(what).append(": ").append(code);
        msg.append("; all eight layers and depth take ").append(gibibytes(total));
        msg.append("): use a smaller --width/--height");
        core::failEnvironment(msg);
    }

    void makeTargets(int w, int h) {
        GLint maxRb = glInteger(GL_MAX_RENDERBUFFER_SIZE), maxTex = glInteger(GL_MAX_TEXTURE_SIZE);
        GLint viewport[2] = {0, 0};
        glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
        int limit = std::min({maxRb, maxTex, viewport[0], viewport[1]});
        if (w < 1 || h < 1 || w > limit || h > limit)
            core::fail("image size " + std::to_string(w) + "x" + std::to_string(h) +
                       " is outside what this GL implementation renders (1 to " + std::to_string(limit) +
                       " pixels a side)");
        releaseTargets();
        while (glGetError() != GL_NO_ERROR) {
        } // only the errors of these allocations count below
        width = w;
        height = h;
        std::array<GLenum, kLayerCount> attachments;
        for (int i = 0; i < kLayerCount; ++i) attachments[size_t(i)] = GLenum(GL_COLOR_ATTACHMENT0 + i);

        glGenFramebuffers(1, &fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glGenTextures(kLayerCount, layers.data());
        for (int i = 0; i < kLayerCount; ++i) {
            const LayerFormat& f = kLayerFormats[size_t(i)];
            glBindTexture(GL_TEXTURE_2D, layers[size_t(i)]);
            glTexImage2D(GL_TEXTURE_2D, 0, GLint(f.internal), w, h, 0, f.format, f.type, nullptr);
            checkAllocation(kLayerNames[size_t(i)], 1);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            glFramebufferTexture2D(GL_FRAMEBUFFER, attachments[size_t(i)], GL_TEXTURE_2D, layers[size_t(i)], 0);
        }
        glGenRenderbuffers(1, &depth);
        glBindRenderbuffer(GL_RENDERBUFFER, depth);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
        checkAllocation("depth", 1);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
        glDrawBuffers(kLayerCount, attachments.data());
        checkComplete("single-sample");

        if (msaa > 1) {
            glGenFramebuffers(1, &msFbo);
            glBindFramebuffer(GL_FRAMEBUFFER, msFbo);
            glGenRenderbuffers(kLayerCount, msLayers.data());
            for (int i = 0; i < kLayerCount; ++i) {
                glBindRenderbuffer(GL_RENDERBUFFER, msLayers[size_t(i)]);
                glRenderbufferStorageMultisample(GL_RENDERBUFFER, msaa, kLayerFormats[size_t(i)].internal, w, h);
                checkAllocation(kLayerNames[size_t(i)], msaa);
                glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachments[size_t(i)], GL_RENDERBUFFER, msLayers[size_t(i)]);
            }
            glGenRenderbuffers(1, &msDepth);
            glBindRenderbuffer(GL_RENDERBUFFER, msDepth);
            glRenderbufferStorageMultisample(GL_RENDERBUFFER, msaa, GL_DEPTH_COMPONENT32F, w, h);
            checkAllocation("depth", msaa);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msDepth);
            glDrawBuffers(kLayerCount, attachments.data());
            checkComplete("multisampled");
        }
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }

    void draw(const FrameParams& p) {
        SD_CHECK(p.shading != core::ShadingMode::Exact);
        glBindFramebuffer(GL_FRAMEBUFFER, msaa > 1 ? msFbo : fbo);
        glViewport(0, 0, width, height);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
        glDisable(GL_CULL_FACE); // both sides are drawn; the two-sided rule shades the back
        glDisable(GL_BLEND);
        if (msaa > 1) glEnable(GL_MULTISAMPLE);
        const glm::vec4 background(scene.background, 0.0f); // alpha 0 where nothing is seen
        const glm::vec4 zero(0.0f);
        const GLuint noObject[4] = {0, 0, 0, 0};
        const float farDepth = 1.0f;
        glClearBufferfv(GL_COLOR, 0, glm::value_ptr(background));
        for (int i = 1; i < 7; ++i) glClearBufferfv(GL_COLOR, i, glm::value_ptr(zero));
        glClearBufferuiv(GL_COLOR, 7, noObject);
        glClearBufferfv(GL_DEPTH, 0, &farDepth);

        const bool flat = p.shading == core::ShadingMode::Flat;
        if (flat) uploadFlatMeshes();
        const SurfaceProgram& prog = programs[p.shading == core::ShadingMode::Flat      ? 0
                                              : p.shading == core::ShadingMode::Gouraud ? 1
                                                                                        : 2];
        glUseProgram(prog.id);
        glm::mat4 viewFromWorld = p.camera.viewFromWorld();
        glm::mat4 clipFromWorld = p.camera.clipFromView(float(width) / float(height)) * viewFromWorld;
        glUniformMatrix4fv(prog.clipFromWorld, 1, GL_FALSE, glm::value_ptr(clipFromWorld));
        glUniformMatrix4fv(prog.viewFromWorld, 1, GL_FALSE, glm::value_ptr(viewFromWorld));
        glUniform3fv(prog.eye, 1, glm::value_ptr(p.camera.eye));
        glUniform1i(prog.twoSided, scene.twoSided ? 1 : 0);
        glUniform1i(prog.specularModel, p.specularModel == core::SpecularModel::Phong ? 0 : 1);
        glUniform1i(prog.lightCount, GLint(scene.lights.size()));
        glActiveTexture(GL_TEXTURE0 + kUnitLights);
        glBindTexture(GL_TEXTURE_BUFFER, lightTexture);
        glActiveTexture(GL_TEXTURE0 + kUnitTexture);

        const core::Material defaultMaterial;
        for (const Draw& d : draws) {
            const core::Material& m = d.material >= 0 ? scene.materials[size_t(d.material)] : defaultMaterial;
            glUniform3fv(prog.ka, 1, glm::value_ptr(m.ambient));
            glUniform3fv(prog.kd, 1, glm::value_ptr(m.diffuse));
            glUniform3fv(prog.ks, 1, glm::value_ptr(m.specular));
            glUniform3fv(prog.ke, 1, glm::value_ptr(m.emission));
            glUniform1f(prog.shininess, m.shininess);
            bool textured = m.texture >= 0 && size_t(m.texture) < textures.size();
            glUniform1i(prog.hasTexture, textured ? 1 : 0);
            glBindTexture(GL_TEXTURE_2D, textured ? textures[size_t(m.texture)] : whiteTexture);
            glUniform1ui(prog.objectId, GLuint(d.object + 1));
            if (flat) {
                glBindVertexArray(objects[d.object].flatVao);
                glDrawArrays(GL_TRIANGLES, d.firstVertex, d.indexCount);
            } else {
                glBindVertexArray(objects[d.object].vao);
                glDrawElements(GL_TRIANGLES, d.indexCount, GL_UNSIGNED_INT,
                               reinterpret_cast<const void*>(d.indexOffset));
            }
        }
        glBindVertexArray(0);

        if (msaa > 1) { // resolve each layer into its texture (integer ids: one sample, no average)
            glBindFramebuffer(GL_READ_FRAMEBUFFER, msFbo);
            glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
            for (int i = 0; i < kLayerCount; ++i) {
                GLenum att = GLenum(GL_COLOR_ATTACHMENT0 + i);
                glReadBuffer(att);
                glDrawBuffers(1, &att);
                glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
            }
            std::array<GLenum, kLayerCount> all;
            for (int i = 0; i < kLayerCount; ++i) all[size_t(i)] = GLenum(GL_COLOR_ATTACHMENT0 + i);
            glDrawBuffers(kLayerCount, all.data());
        }
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }

    // Reads layer i of the resolved targets into `out` (GL rows, bottom first).
    template <class T>
    void readLayer(int i, std::vector<T>& out) const {
        const LayerFormat& f = kLayerFormats[size_t(i)];
        out.resize(size_t(width) * size_t(height) * size_t(f.channels));
        glReadBuffer(GLenum(GL_COLOR_ATTACHMENT0 + i));
        glReadPixels(0, 0, width, height, f.format, f.type, out.data());
    }

    core::Frame readback() const {
        // The frame's layers and one read buffer live in host memory at once: refuse a size the
        // machine cannot hold (exit 3) before allocating, rather than be killed part-way.
        double need = double(width) * double(height) *
                      double(sizeof(glm::vec4) * 2 + sizeof(glm::vec3) * 5 + sizeof(float) + sizeof(uint32_t) +
                             sizeof(glm::vec2));
        double have = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
        if (have > 0 && need > have)
            core::failEnvironment("reading back the " + std::to_string(width) + "x" + std::to_string(height) +
                                  " frame needs " + gibibytes(need) + " of memory; this machine has " +
                                  gibibytes(have) + ": use a smaller --width/--height");
        core::Frame frame;
        frame.width = width;
        frame.height = height;
        size_t n = frame.pixelCount();
        frame.color.resize(n);
        frame.ambient.resize(n);
        frame.diffuse.resize(n);
        frame.specular.resize(n);
        frame.emission.resize(n);
        frame.normal.resize(n);
        frame.depth.resize(n);
        frame.object.resize(n);
        frame.uv.resize(n);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        std::vector<float> buf;
        std::vector<uint32_t> ids;
        // GL row r is image row height - 1 - r: images have row 0 at the top.
        auto dst = [&](size_t i) { return (size_t(height) - 1 - i / size_t(width)) * size_t(width) + i % size_t(width); };
        readLayer(0, buf);
        for (size_t i = 0; i < n; ++i) frame.color[dst(i)] = glm::make_vec4(&buf[4 * i]);
        std::array<std::vector<glm::vec3>*, 4> parts = {&frame.ambient, &frame.diffuse, &frame.specular, &frame.emission};
        for (int l = 0; l < 4; ++l) {
            readLayer(1 + l, buf);
            for (size_t i = 0; i < n; ++i) (*parts[size_t(l)])[dst(i)] = glm::make_vec3(&buf[4 * i]);
        }
        readLayer(5, buf);
        for (size_t i = 0; i < n; ++i) {
            frame.normal[dst(i)] = glm::make_vec3(&buf[4 * i]);
            frame.depth[dst(i)] = buf[4 * i + 3];
        }
        readLayer(6, buf);
        for (size_t i = 0; i < n; ++i) frame.uv[dst(i)] = glm::make_vec2(&buf[2 * i]);
        readLayer(7, ids);
        for (size_t i = 0; i < n; ++i) {
            // Every id is 0 or an object's: anything else is a draw the driver did not finish (it
            // stops a --shader that never ends and leaves the attachments half written).
            if (ids[i] > scene.objects.size()) {
                const std::string what = "object id " + std::to_string(ids[i]) + " at pixel " +
                                         std::to_string(dst(i) % size_t(width)) + ", " +
                                         std::to_string(dst(i) / size_t(width)) + " of a scene with " +
                                         std::to_string(scene.objects.size()) + " objects: the draw did not finish";
                if (!userShader.empty()) // the driver stops a shader that never returns
                    core::fail(userShader + ": the render holds " + what + " (does userShade always return?)");
                core::failEnvironment("the GL driver returned " + what);
            }
            frame.object[dst(i)] = ids[i];
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
        return frame;
    }
};

SceneRenderer::SceneRenderer(const core::Scene& scene, int width, int height, int msaa, const UserShader* shader)
    : impl_(std::make_unique<Impl>(scene)) {
    if (glInteger(GL_MAX_DRAW_BUFFERS) < kLayerCount || glInteger(GL_MAX_COLOR_ATTACHMENTS) < kLayerCount)
        core::failEnvironment("this GL implementation has fewer than 8 draw buffers (GL 3.3 guarantees 8)");
    if (msaa < 1) core::fail("--msaa " + std::to_string(msaa) + ": the sample count must be at least 1");
    if (msaa > 1) {
        GLint maxSamples = std::min(glInteger(GL_MAX_SAMPLES), glInteger(GL_MAX_INTEGER_SAMPLES));
        if (msaa > maxSamples)
            core::fail("--msaa " + std::to_string(msaa) + ": this GL implementation takes at most " +
                       std::to_string(maxSamples) + " samples for float and integer targets");
    }
    impl_->msaa = msaa;
    if (shader) {
        const size_t nul = shader->source.find('\0');
        if (nul != std::string::npos)
            core::fail(shader->name + ": not a GLSL text file (a NUL byte at offset " + std::to_string(nul) + ")");
        impl_->userShader = shader->name;
    }
    impl_->programs[0].init(buildProgram("#define MODE_FLAT 1\n", "surface.vert", "surface.frag", true, shader));
    impl_->programs[1].init(buildProgram("#define MODE_GOURAUD 1\n", "surface.vert", "surface.frag", true, shader));
    impl_->programs[2].init(buildProgram("#define MODE_PHONG 1\n", "surface.vert", "surface.frag", true, shader));
    impl_->uploadMeshes();
    impl_->uploadLights();
    impl_->uploadTextures();
    impl_->makeTargets(width, height);
}

SceneRenderer::~SceneRenderer() {
    Impl& m = *impl_;
    m.releaseTargets();
    for (auto& ob : m.objects) {
        if (ob.vao) glDeleteVertexArrays(1, &ob.vao);
        glDeleteBuffers(4, ob.buffers.data());
        if (ob.flatVao) glDeleteVertexArrays(1, &ob.flatVao);
        glDeleteBuffers(3, ob.flatBuffers.data());
    }
    glDeleteTextures(GLsizei(m.textures.size()), m.textures.data());
    GLuint names[2] = {m.whiteTexture, m.lightTexture};
    glDeleteTextures(2, names);
    glDeleteBuffers(1, &m.lightBuffer);
    for (auto& p : m.programs)
        if (p.id) glDeleteProgram(p.id);
}

void SceneRenderer::resize(int width, int height) { impl_->makeTargets(width, height); }
void SceneRenderer::prepare(core::ShadingMode shading) {
    if (shading == core::ShadingMode::Flat) impl_->uploadFlatMeshes();
}
void SceneRenderer::draw(const FrameParams& params) { impl_->draw(params); }
void SceneRenderer::finish() { glFinish(); }
core::Frame SceneRenderer::readback() const { return impl_->readback(); }
unsigned SceneRenderer::layerTexture(Layer layer) const { return impl_->layers[size_t(layer)]; }
std::vector<core::MipLevel> SceneRenderer::readTextureLevels(size_t index) const {
    glBindTexture(GL_TEXTURE_2D, impl_->textures.at(index));
    GLint maxLevel = 0;
    glGetTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, &maxLevel);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    std::vector<core::MipLevel> levels;
    for (GLint d = 0; d <= maxLevel; ++d) {
        core::MipLevel m;
        glGetTexLevelParameteriv(GL_TEXTURE_2D, d, GL_TEXTURE_WIDTH, &m.width);
        glGetTexLevelParameteriv(GL_TEXTURE_2D, d, GL_TEXTURE_HEIGHT, &m.height);
        m.texels.resize(size_t(m.width) * size_t(m.height));
        glGetTexImage(GL_TEXTURE_2D, d, GL_RGBA, GL_FLOAT, m.texels.data());
        levels.push_back(std::move(m));
    }
    return levels;
}
int SceneRenderer::width() const { return impl_->width; }
int SceneRenderer::height() const { return impl_->height; }

} // namespace gl
