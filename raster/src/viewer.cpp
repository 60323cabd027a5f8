// The interactive viewer: the same SceneRenderer as `raster`, shown in a GLFW window through a
// full-screen pass that encodes one layer for display, with the HUD on top and the key script run
// one step a frame.
#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "gl/viewer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "gl_program.h"
#include "core/image.h"
#include "gl/renderer.h"
#include "driver_pin.h"
#include "compare_view.h"
#include "hud.h"
#include "reference_worker.h"
#include "tessellation.h"
#include "viewer_display.h"
#include "viewer_input.h"
#include "wireframe.h"
#include "shader_sources.h"

namespace gl {
namespace {

using namespace detail; // the view state and its input handling (viewer_input.h)

ViewState& stateOf(GLFWwindow* w) { return *static_cast<ViewState*>(glfwGetWindowUserPointer(w)); }

void onKey(GLFWwindow* w, int key, int, int action, int) {
    if (action == GLFW_PRESS) applyKey(stateOf(w), key);
}

thread_local std::string viewerGlfwError;
void onViewerGlfwError(int, const char* text) { viewerGlfwError = text ? text : "unknown"; }

// A scale that is a power of two as the HUD shows it: x4, x1, x1/64.
std::string powerOfTwo(double scale) {
    char text[32];
    if (scale >= 1) std::snprintf(text, sizeof text, "x%g", scale);
    else std::snprintf(text, sizeof text, "x1/%g", 1.0 / scale);
    return text;
}

void onMouseButton(GLFWwindow* w, int button, int action, int) {
    ViewState& s = stateOf(w);
    double x = 0, y = 0;
    glfwGetCursorPos(w, &x, &y);
    int width = 1, height = 1;
    glfwGetWindowSize(w, &width, &height);
    if (button == GLFW_MOUSE_BUTTON_RIGHT) {
        if (action == GLFW_PRESS) pressRight(s, x, y);
        else s.draggingLight = false;
    } else if (button == GLFW_MOUSE_BUTTON_LEFT) {
        if (action == GLFW_PRESS) pressLeft(s, x, y, width);
        else releaseLeft(s);
    }
}

void onCursor(GLFWwindow* w, double x, double y) {
    int width = 1, height = 1;
    glfwGetWindowSize(w, &width, &height);
    moveCursor(stateOf(w), x, y, width, height);
}

void onScroll(GLFWwindow* w, double, double dy) {
    ViewState& s = stateOf(w);
    glm::vec3 offset = s.camera.eye - s.camera.target;
    float scale = std::pow(0.9f, float(dy)); // one wheel step: 10 % closer
    float r = std::max(glm::length(offset) * scale, s.camera.near * 2.0f);
    s.camera.eye = s.camera.target + glm::normalize(offset) * r;
}

GLuint displayProgram() {
    auto source = [](const char* file) { return "#version 330 core\n" + std::string(detail::shaderSource(file)); };
    return detail::linkProgram(source("display.vert"), source("display.frag"), "the viewer's display program");
}

// The window's back buffer as an 8-bit-ready image (values already display-encoded).
core::Image grabBackBuffer(int width, int height) {
    std::vector<float> rgb(size_t(width) * size_t(height) * 3);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, width, height, GL_RGB, GL_FLOAT, rgb.data());
    core::Image img;
    img.width = width;
    img.height = height;
    img.channels = {"R", "G", "B"};
    img.linear = false;
    img.pixels.resize(rgb.size());
    size_t row = size_t(width) * 3;
    for (int y = 0; y < height; ++y) // GL rows bottom first; files top first
        std::copy_n(&rgb[size_t(height - 1 - y) * row], row, &img.pixels[size_t(y) * row]);
    return img;
}

// Rounds the scene's extent into a depth scale for the depth view.
float depthScale(const core::Scene& scene) {
    core::Bounds b;
    for (const auto& o : scene.objects)
        for (const auto& p : o.mesh.positions) b.extend(p);
    if (b.empty()) return 1.0f;
    float far = glm::length(scene.camera.eye - 0.5f * (b.lo + b.hi)) + 0.5f * glm::length(b.hi - b.lo);
    return 1.0f / std::max(far, 1e-6f);
}

// A frame of width x height holding `color` and `specular` (row 0 at the top), the other layers
// background: what the live metrics compare.
core::Frame metricsFrame(int width, int height, glm::vec3 background, std::vector<glm::vec4> color,
                         std::vector<glm::vec3> specular) {
    core::Frame f;
    f.resize(width, height, background);
    f.color = std::move(color);
    f.specular = std::move(specular);
    return f;
}

// The raster's colour and specular layers of this frame as metricsFrame() (GL rows bottom first).
core::Frame rasterLayers(const SceneRenderer& renderer, glm::vec3 background) {
    int w = renderer.width(), h = renderer.height();
    std::vector<glm::vec4> color(size_t(w) * size_t(h)), spec4(color.size()), flipped(color.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D, renderer.layerTexture(Layer::Color));
    glGetTexImage(GL_TEXTURE_2D, 0, GL_RGBA, GL_FLOAT, flipped.data());
    for (int y = 0; y < h; ++y)
        std::copy_n(&flipped[size_t(h - 1 - y) * size_t(w)], w, &color[size_t(y) * size_t(w)]);
    glBindTexture(GL_TEXTURE_2D, renderer.layerTexture(Layer::Specular));
    glGetTexImage(GL_TEXTURE_2D, 0, GL_RGBA, GL_FLOAT, flipped.data());
    std::vector<glm::vec3> specular(color.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) specular[size_t(y) * size_t(w) + size_t(x)] = glm::vec3(flipped[size_t(h - 1 - y) * size_t(w) + size_t(x)]);
    return metricsFrame(w, h, background, std::move(color), std::move(specular));
}

// The scene with the keys' changes: generated shapes tessellated again, shininess scaled, point
// and spot lights moved.
core::Scene liveScene(const core::Scene& scene, const ViewState& s) {
    core::Scene live = scene;
    retessellate(live, s.tessellation);
    for (core::Material& m : live.materials) m.shininess *= s.shininessScale;
    for (size_t i = 0; i < live.lights.size(); ++i) live.lights[i].position = s.lightPositions[i];
    return live;
}


// The HUD's text: the state on the first line, the tessellation (triangles of each object) on the
// second, the shininess scale and selected light on the third, the frame time on the fourth; then
// the comparison's lines (`compare`); H adds the key list.
std::vector<std::string> hudLines(const core::Scene& scene, const ViewState& s, double frameMs,
                                  const std::vector<std::string>& compare) {
    std::vector<std::string> lines;
    lines.push_back(std::string("mode ") + core::toString(s.shading) + "  spec " + core::specularModelName(s.specularModel) +
                    "  aov " + kAovs[s.aov].name);
    std::string tris = "tris " + std::to_string(scene.triangleCount());
    if (s.tessellation != 0) // the level + and - set: segments, rings and subdivisions times this
        tris += " (tess " + powerOfTwo(std::ldexp(1.0, s.tessellation)) + ")";
    if (!scene.objects.empty()) tris += ":";
    for (size_t i = 0; i < scene.objects.size(); ++i)
        tris += (i ? ", " : " ") + std::string(core::toString(scene.objects[i].shape)) + " " + std::to_string(scene.objects[i].mesh.triangleCount());
    lines.push_back(tris);
    char light[96] = "";
    if (s.light >= 0) {
        glm::vec3 p = s.lightPositions[size_t(s.light)];
        std::snprintf(light, sizeof light, "  light %d (%.2f %.2f %.2f)", s.light + 1, double(p.x), double(p.y),
                      double(p.z));
    }
    char shine[160];
    std::snprintf(shine, sizeof shine, "shininess %s%s", powerOfTwo(double(s.shininessScale)).c_str(), light);
    lines.push_back(shine);
    char frame[64];
    std::snprintf(frame, sizeof frame, "frame %.1f ms   h: keys", frameMs);
    lines.push_back(frame);
    lines.insert(lines.end(), compare.begin(), compare.end());
    if (s.showKeys) {
        lines.push_back("drag: orbit  wheel: zoom");
        lines.push_back("1 flat  2 gouraud  3 phong");
        lines.push_back("b phong/blinn-phong  a next aov");
        lines.push_back("w wireframe  v vertex dots");
        lines.push_back("brackets: shininess  +/- tessellation");
        lines.push_back("tab next light  right drag: move it");
        lines.push_back("c compare  e exact/twin reference");
        lines.push_back("s screenshot  h keys  q/esc quit");
    }
    return lines;
}

} // namespace

std::string liveMetricsLine(double rmse, double flip, double specularLoss, int highlightsMissed, size_t highlights) {
    char line[128];
    // Rounded to the 3 decimals shown first, so a loss of -0.0001 reads 0.000, not -0.000.
    double loss = std::round(specularLoss * 1000) / 1000;
    if (loss == 0) loss = 0;
    std::snprintf(line, sizeof line, "rmse %.4f  flip %.4f\nspec loss %.3f  missed %d of %zu", rmse, flip, loss,
                  highlightsMissed, highlights);
    return line;
}

std::string screenshotName(int n) {
    char name[32];
    std::snprintf(name, sizeof name, "shot-%04d.png", n);
    return name;
}

void runViewer(const core::Scene& scene, const ViewerOptions& options) {
    if (options.shading == core::ShadingMode::Exact)
        core::fail("shading mode 'exact' is ray-only; the viewer takes phong, gouraud or flat");
    glfwSetErrorCallback(onViewerGlfwError);
    if (!glfwInit())
        core::failEnvironment("view needs a display: glfwInit failed (" + viewerGlfwError +
                              "); set DISPLAY or run under xvfb-run -a");
    struct Terminate {
        ~Terminate() { glfwTerminate(); }
    } terminate;
    detail::catchDisplayLoss(); // the X server gone mid-run: one line, exit 3
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(scene.width, scene.height, "shadediff view", nullptr, nullptr);
    if (!window)
        core::failEnvironment("view could not open an OpenGL 3.3 core window (" + viewerGlfwError +
                              "); install Mesa's GL drivers (libgl1-mesa-dri) or use another display");
    struct Destroy {
        GLFWwindow* w;
        ~Destroy() { glfwDestroyWindow(w); }
    } destroy{window};
    detail::pinDriverModulesForSanitizers();
    glfwMakeContextCurrent(window);
    bool scripted = options.frames > 0 || !options.keys.empty();
    glfwSwapInterval(scripted ? 0 : 1); // scripted runs do not wait for vsync
    if (options.verbose)
        std::fprintf(stderr, "shadediff: view: glfw: GL_RENDERER %s, GL_VERSION %s\n",
                     reinterpret_cast<const char*>(glGetString(GL_RENDERER)),
                     reinterpret_cast<const char*>(glGetString(GL_VERSION)));

    ViewState state;
    state.camera = scene.camera;
    for (const core::Light& l : scene.lights) {
        state.lightPositions.push_back(l.position);
        state.lightTypes.push_back(l.type);
    }
    state.light = nextMovableLight(state, -1);
    state.shading = options.shading;
    state.specularModel = scene.specularModel;
    glfwSetWindowUserPointer(window, &state);
    glfwSetKeyCallback(window, onKey);
    glfwSetMouseButtonCallback(window, onMouseButton);
    glfwSetCursorPosCallback(window, onCursor);
    glfwSetScrollCallback(window, onScroll);

    int fbWidth = 0, fbHeight = 0;
    glfwGetFramebufferSize(window, &fbWidth, &fbHeight);
    fbWidth = std::max(fbWidth, 1);
    fbHeight = std::max(fbHeight, 1);
    // The scene as the keys changed it (shininess, light positions); the renderer is made again
    // when it changes (it uploads materials and lights once).
    core::Scene live = scene;
    int liveVersion = 0, rendererVersion = 0, wireframeTessellation = 0;
    int liveTessellation = 0;
    bool tessellationRefused = false; // the last + would have made more than kMaxViewerTriangles
    bool nothingToTessellate = false; // the last + or - found only quads and meshes
    auto renderer = std::make_unique<SceneRenderer>(live, fbWidth, fbHeight);
    GLuint display = displayProgram();
    GLuint emptyVao = 0; // core profile: a draw needs a bound vertex array, even without attributes
    glGenVertexArrays(1, &emptyVao);
    glUseProgram(display);
    glUniform1i(glGetUniformLocation(display, "uLayer"), 0);
    glUniform1i(glGetUniformLocation(display, "uObjectLayer"), 1);
    glUniform1f(glGetUniformLocation(display, "uDepthScale"), depthScale(scene));
    GLint kindLoc = glGetUniformLocation(display, "uKind");
    std::optional<detail::Hud> hud;
    if (options.hud) hud.emplace(options.drawText);
    std::optional<detail::Wireframe> wireframe; // made by the first key W or V
    detail::ReferenceView dotsView;            // what the dots' colours were computed for
    bool dotsValid = false;
    // The live reference: started by the first key C (its thread and textures cost nothing before).
    std::optional<detail::ReferenceWorker> worker;
    std::optional<detail::ComparePass> comparePass;
    detail::ReferenceView requested;
    uint64_t requestedGeneration = 0, shownGeneration = 0;
    bool shownFull = false, referenceFailed = false;
    double shownSeconds = 0;
    detail::ReferenceImage shownImage; // the full reference shown, kept for the metrics
    std::string metricsLine; // the live metrics against the shown full reference, current view only
    core::ShadingMode metricsShading = core::ShadingMode::Exact; // the raster mode metricsLine is of
    // The live metrics are computed on their own thread (options.liveMetrics), one job at a time;
    // a result for an older view or mode is dropped.
    std::future<std::string> metricsJob;
    uint64_t metricsJobGeneration = 0;
    core::ShadingMode metricsJobShading = core::ShadingMode::Exact;

    int frame = 0, screenshots = 0;
    int failedShots = 0, firstShotExit = 0; // key S's shots that could not be written
    std::string firstShotFailure, shotError; // the first failure's message; the HUD's line for the last
    size_t step = 0; // the next script step
    int waitLeft = 0; // frames of the current `wait` still to draw
    double titleTime = 0, frameMs = 0;
    bool referenceBusy = false; // the reference thread was rendering during this frame
    std::vector<double> quietMs, busyMs; // frame times for --stats, the first two frames left out
    auto last = std::chrono::steady_clock::now();
    for (;;) {
        int w = 0, h = 0;
        glfwGetFramebufferSize(window, &w, &h);
        if (w > 0 && h > 0 && (w != renderer->width() || h != renderer->height())) renderer->resize(w, h);
        // One script step before each frame: a key acts on this frame (S saves it), a wait of N
        // frames draws this one and N - 1 more.
        if (waitLeft > 0) {
            --waitLeft;
        } else if (step < options.keys.size()) {
            const KeyStep& k = options.keys[step];
            // A sync holds the script (frames still drawn) until the reference of the view is full.
            bool converged = state.compare == Compare::Off || !options.renderReference || referenceFailed ||
                             (shownFull && shownGeneration == requestedGeneration &&
                              (!options.liveMetrics || !metricsLine.empty()));
            if (!k.sync || converged) ++step;
            if (k.wait > 0) {
                waitLeft = k.wait - 1;
            } else if (k.drag && k.right) {
                pressRight(state, k.from[0], k.from[1]);
                moveCursor(state, k.to[0], k.to[1], renderer->width(), renderer->height());
                state.draggingLight = false;
            } else if (k.drag) {
                pressLeft(state, k.from[0], k.from[1], renderer->width());
                moveCursor(state, k.to[0], k.to[1], renderer->width(), renderer->height());
                releaseLeft(state);
            } else if (k.key) {
                applyKey(state, k.key);
            }
        }
        // Q, Esc or the window closed (by a key of the script or of the user, or by the window
        // manager): this frame is still drawn, so that --screenshot saves the view being left.
        const bool quitting = state.quit || glfwWindowShouldClose(window);
        if (state.version != liveVersion) {
            if (state.tessellation != liveTessellation) {
                nothingToTessellate = !hasGeneratedShapes(scene);
                tessellationRefused = !nothingToTessellate && triangleCountAt(scene, state.tessellation) > kMaxViewerTriangles;
                if (tessellationRefused || nothingToTessellate) state.tessellation = liveTessellation;
                liveTessellation = state.tessellation;
            }
            live = liveScene(scene, state);
            liveVersion = state.version;
        }
        if (rendererVersion != liveVersion) {
            int rw = renderer->width(), rh = renderer->height();
            renderer.reset(); // frees its GL objects before the new one makes its own
            renderer = std::make_unique<SceneRenderer>(live, rw, rh);
            rendererVersion = liveVersion;
        }

        FrameParams params;
        params.shading = state.shading;
        params.specularModel = state.specularModel;
        params.camera = state.camera;
        renderer->draw(params);

        const AovView& aov = kAovs[state.aov];
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, renderer->width(), renderer->height());
        glDisable(GL_DEPTH_TEST);
        glUseProgram(display);
        glUniform1i(kindLoc, aov.kind);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, renderer->layerTexture(aov.kind == 3 ? Layer::Color : aov.layer));
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, renderer->layerTexture(Layer::Object));
        glBindVertexArray(emptyVao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindVertexArray(0);
        if (state.wireframe || state.dots) {
            if (wireframe && wireframeTessellation != liveTessellation) {
                wireframe.reset(); // the edges and dots of the shapes as they were tessellated
                dotsValid = false;
            }
            if (!wireframe) {
                wireframe.emplace(live);
                wireframeTessellation = liveTessellation;
            }
            // The dots' colours depend on the eye, the lights, the shininess and the specular model.
            detail::ReferenceView dotsNow{state.camera, state.specularModel, core::ShadingMode::Gouraud, 0, 0, liveVersion};
            if (state.dots && (!dotsValid || !detail::sameView(dotsNow, dotsView))) {
                wireframe->setDots(live, state.camera, state.specularModel);
                dotsView = dotsNow;
                dotsValid = true;
            }
            wireframe->draw(state.camera, renderer->layerTexture(Layer::NormalDepth), renderer->width(),
                            renderer->height(), state.wireframe, state.dots);
        }

        std::vector<std::string> compareLines;
        if (state.compare != Compare::Off && !options.renderReference) {
            compareLines.push_back("compare: no reference renderer");
        } else if (state.compare != Compare::Off) {
            if (!worker) {
                worker.emplace(live, options.renderReference);
                comparePass.emplace(options.colorMap);
            }
            detail::ReferenceView view{state.camera, state.specularModel,
                                       state.referenceExact ? core::ShadingMode::Exact : state.shading,
                                       renderer->width(), renderer->height(), liveVersion};
            if (requestedGeneration == 0 || !detail::sameView(view, requested)) {
                if (view.sceneVersion != requested.sceneVersion) worker->setScene(live);
                requested = view;
                requestedGeneration = worker->request(view);
                referenceFailed = false;
                metricsLine.clear();
            }
            detail::ReferenceImage image;
            if (worker->take(image)) {
                if (!image.error.empty()) {
                    if (image.generation == requestedGeneration && !referenceFailed)
                        std::fprintf(stderr, "shadediff: view: the reference failed: %s\n", image.error.c_str());
                    referenceFailed = image.generation == requestedGeneration;
                } else if (image.generation >= shownGeneration) {
                    comparePass->upload(image);
                    shownGeneration = image.generation;
                    shownFull = image.full;
                    shownSeconds = image.seconds;
                    if (image.full) shownImage = std::move(image);
                }
            }
            // The metrics of the full reference against this frame's raster: again when either changes.
            if (metricsJob.valid() && metricsJob.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
                std::string line;
                try {
                    line = metricsJob.get();
                } catch (const std::exception& e) {
                    line = std::string("metrics failed: ") + e.what();
                }
                if (metricsJobGeneration == requestedGeneration && metricsJobShading == state.shading) {
                    metricsLine = line;
                    metricsShading = state.shading;
                }
            }
            if (options.liveMetrics && !metricsJob.valid() && shownFull && shownGeneration == requestedGeneration &&
                (metricsLine.empty() || metricsShading != state.shading)) {
                core::Frame ref = metricsFrame(shownImage.width, shownImage.height, scene.background,
                                               shownImage.color, shownImage.specular);
                metricsJob = std::async(std::launch::async, options.liveMetrics, std::move(ref),
                                        rasterLayers(*renderer, scene.background));
                metricsJobGeneration = requestedGeneration;
                metricsJobShading = state.shading;
            }
            referenceBusy = worker->busy();
            int cw = renderer->width(), ch = renderer->height();
            const bool flickerShowsReference = comparePass->hasImage() && (frame / kFlickerFrames) % 2 == 1;
            if (comparePass->hasImage()) {
                if (state.compare == Compare::Split) {
                    int x = dividerColumn(state.divider, cw);
                    comparePass->drawReference(x + 1, cw, cw, ch);
                    glEnable(GL_SCISSOR_TEST); // the divider: one white column
                    glScissor(x, 0, 1, ch);
                    glClearColor(1, 1, 1, 1);
                    glClear(GL_COLOR_BUFFER_BIT);
                    glDisable(GL_SCISSOR_TEST);
                } else if (state.compare == Compare::Flicker) {
                    if (flickerShowsReference) comparePass->drawReference(0, cw, cw, ch);
                } else {
                    comparePass->drawDifference(renderer->layerTexture(Layer::Color), cw, ch);
                    comparePass->drawColorBar(cw, ch);
                }
            }
            char line[160];
            bool current = shownGeneration == requestedGeneration;
            std::snprintf(line, sizeof line, "%s vs ref %s: %s", kCompareNames[int(state.compare)],
                          core::toString(requested.mode),
                          referenceFailed               ? "failed"
                          : !comparePass->hasImage()    ? "rendering"
                          : current && shownFull        ? "full"
                          : current                     ? "coarse, rendering"
                                                        : "old view, rendering");
            compareLines.push_back(line);
            if (state.compare == Compare::Flicker) compareLines.push_back(flickerShowsReference ? "flicker: ref" : "flicker: raster");
            if (comparePass->hasImage()) {
                std::snprintf(line, sizeof line, "ref render %.2f s%s", shownSeconds,
                              state.compare == Compare::Difference ? "  bar: |ref - raster| 0 to 0.1" : "");
                compareLines.push_back(line);
            }
            for (size_t b = 0; b < metricsLine.size();) { // one HUD line each
                size_t e = std::min(metricsLine.find('\n', b), metricsLine.size());
                compareLines.push_back(metricsLine.substr(b, e - b));
                b = e + 1;
            }
        }
        if (tessellationRefused)
            compareLines.insert(compareLines.begin(), "+ refused: over " + std::to_string(kMaxViewerTriangles) + " tris");
        if (nothingToTessellate) compareLines.insert(compareLines.begin(), "+/-: nothing to tessellate");
        if (state.screenshotRequested) shotError.clear(); // a new shot: the last failure's line goes
        if (!shotError.empty()) compareLines.insert(compareLines.begin(), shotError);
        if (hud) hud->draw(hudLines(live, state, frameMs, compareLines), renderer->width(), renderer->height());

        ++frame;
        bool scriptDone = !options.keys.empty() && step >= options.keys.size() && waitLeft == 0;
        bool lastFrame = quitting || (options.frames > 0 ? frame >= options.frames : scriptDone);
        auto save = [&](const std::filesystem::path& file) {
            // --screenshot was checked before the window opened; key S's names are checked here
            // (the same rule). core::writeImage writes a temporary file and renames it into place.
            core::checkNotOverwritingInput(file, scene.inputs);
            core::writeImage(grabBackBuffer(renderer->width(), renderer->height()), file);
            std::fprintf(stderr, "shadediff: view: saved %s\n", file.string().c_str());
        };
        if (state.screenshotRequested) {
            // A failed shot (a name that is an input or a folder, a full disk) is reported and the
            // session goes on; the run's exit code says so at the end. Its number is not reused.
            std::filesystem::path file = options.shotFolder / screenshotName(++screenshots);
            try {
                save(file);
            } catch (const core::Error& e) {
                std::fprintf(stderr, "shadediff: view: screenshot not saved: %s\n", e.what());
                shotError = "s: " + file.filename().string() + " not saved";
                if (failedShots++ == 0) {
                    firstShotFailure = e.what();
                    firstShotExit = e.exitCode();
                }
            }
            state.screenshotRequested = false;
        }
        if (lastFrame && !options.screenshot.empty()) save(options.screenshot);
        glfwSwapBuffers(window);
        glfwPollEvents();

        auto now = std::chrono::steady_clock::now();
        double ms = std::chrono::duration<double, std::milli>(now - last).count();
        last = now;
        frameMs = frame == 1 ? ms : 0.9 * frameMs + 0.1 * ms; // smoothed for a readable title
        if (frame > 2) (referenceBusy ? busyMs : quietMs).push_back(ms);
        referenceBusy = false;
        titleTime += ms;
        if (titleTime > 250 || frame == 1) {
            titleTime = 0;
            char title[200];
            std::snprintf(title, sizeof title, "shadediff view - %s, %s specular - %s - %.1f ms",
                          core::toString(state.shading), core::specularModelName(state.specularModel), aov.name, frameMs);
            glfwSetWindowTitle(window, title);
        }
        if (lastFrame) break;
    }
    if (options.stats) {
        auto median = [](std::vector<double> v) { // "12.34 ms", or "none" for no frames
            if (v.empty()) return std::string("none");
            std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
            char text[32];
            std::snprintf(text, sizeof text, "%.2f ms", v[v.size() / 2]);
            return std::string(text);
        };
        std::fprintf(stderr,
                     "shadediff: view: %d frames, %dx%d: median frame %s with no reference rendering (%zu frames), "
                     "%s while the reference renders (%zu frames)\n",
                     frame, renderer->width(), renderer->height(), median(quietMs).c_str(), quietMs.size(),
                     median(busyMs).c_str(), busyMs.size());
    }
    glDeleteVertexArrays(1, &emptyVao);
    glDeleteProgram(display);
    if (failedShots > 0)
        throw core::Error(std::to_string(failedShots) + " of " + std::to_string(screenshots) +
                              " screenshots not saved (the first: " + firstShotFailure + ")",
                          firstShotExit);
}

} // namespace gl
