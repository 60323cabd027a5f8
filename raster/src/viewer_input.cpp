// The viewer's input: keys toggle and cycle the state, the left button orbits or moves the split's
// divider, the right button moves the selected light.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "viewer_input.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "tessellation.h"

namespace gl::detail {
namespace {

// Rotates the eye around the target: yaw about the camera's up axis, pitch about its right axis,
// stopping short of the poles so that up never becomes parallel to the view direction.
void orbit(core::Camera& cam, float yaw, float pitch) {
    glm::vec3 up = glm::normalize(cam.up);
    glm::vec3 offset = cam.eye - cam.target;
    offset = glm::vec3(glm::rotate(glm::mat4(1), yaw, up) * glm::vec4(offset, 0));
    glm::vec3 right = glm::normalize(glm::cross(up, offset));
    float r = glm::length(offset);
    float elevation = std::asin(std::clamp(glm::dot(offset, up) / r, -1.0f, 1.0f));
    float limit = glm::radians(89.0f);
    pitch = std::clamp(elevation + pitch, -limit, limit) - elevation;
    offset = glm::vec3(glm::rotate(glm::mat4(1), -pitch, right) * glm::vec4(offset, 0));
    cam.eye = cam.target + offset;
}

// Moves the selected light by a cursor step of (dx, dy) pixels: at the light's view depth one
// pixel is as wide as one pixel of the image plane scaled to that depth, so the light follows the
// cursor.
void dragLight(ViewState& s, double dx, double dy, int height) {
    const core::Camera& c = s.camera;
    glm::vec3& p = s.lightPositions[size_t(s.light)];
    glm::vec3 forward = c.forward();
    glm::vec3 right = glm::normalize(glm::cross(forward, c.up)), up = glm::cross(right, forward);
    float depth = std::max(glm::dot(p - c.eye, forward), c.near);
    float perPixel = 2.0f * depth * std::tan(glm::radians(c.fovy) * 0.5f) / float(std::max(height, 1));
    p += right * float(dx) * perPixel - up * float(dy) * perPixel;
    ++s.version;
}

} // namespace

int dividerColumn(double divider, int width) { return std::clamp(int(std::lround(divider * width)), 0, width - 1); }

// The light after `from` (cyclically) that right-drag can move, -1 when there is none.
int nextMovableLight(const ViewState& s, int from) {
    int n = int(s.lightTypes.size());
    for (int k = 1; k <= n; ++k) {
        int i = ((from < 0 ? -1 : from) + k + n) % n;
        if (s.lightTypes[size_t(i)] == core::LightType::Point || s.lightTypes[size_t(i)] == core::LightType::Spot)
            return i;
    }
    return -1;
}

// One key press, from the keyboard or the script (viewer_keys.cpp lists the keys a script may name).
void applyKey(ViewState& s, int key) {
    switch (key) {
    case GLFW_KEY_1: s.shading = core::ShadingMode::Flat; break;
    case GLFW_KEY_2: s.shading = core::ShadingMode::Gouraud; break;
    case GLFW_KEY_3: s.shading = core::ShadingMode::Phong; break;
    case GLFW_KEY_B:
        s.specularModel = s.specularModel == core::SpecularModel::Phong ? core::SpecularModel::BlinnPhong
                                                                        : core::SpecularModel::Phong;
        break;
    case GLFW_KEY_A: s.aov = (s.aov + 1) % kAovCount; break;
    case GLFW_KEY_S: s.screenshotRequested = true; break;
    case GLFW_KEY_H: s.showKeys = !s.showKeys; break;
    case GLFW_KEY_C: s.compare = Compare((int(s.compare) + 1) % 4); break;
    case GLFW_KEY_E: s.referenceExact = !s.referenceExact; break;
    case GLFW_KEY_W: s.wireframe = !s.wireframe; break;
    case GLFW_KEY_V: s.dots = !s.dots; break;
    case GLFW_KEY_RIGHT_BRACKET:
    case GLFW_KEY_LEFT_BRACKET: {
        float next = std::clamp(s.shininessScale * (key == GLFW_KEY_RIGHT_BRACKET ? 2.0f : 0.5f), 1.0f / 64, 64.0f);
        s.version += next != s.shininessScale;
        s.shininessScale = next;
        break;
    }
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD:
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT: {
        bool up = key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD;
        int next = std::clamp(s.tessellation + (up ? 1 : -1), -kMaxTessellationLevel, kMaxTessellationLevel);
        s.version += next != s.tessellation;
        s.tessellation = next;
        break;
    }
    case GLFW_KEY_TAB: s.light = nextMovableLight(s, s.light); break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: s.quit = true; break;
    default: break;
    }
}

// The left button at window position (x, y) (pixels, top-left origin) in a window `width` wide:
// within 4 pixels of the split's divider it grabs the divider, elsewhere it starts an orbit.
void pressLeft(ViewState& s, double x, double y, int width) {
    bool nearDivider = s.compare == Compare::Split && std::abs(x - dividerColumn(s.divider, width)) <= 4;
    s.draggingDivider = nearDivider;
    s.dragging = !nearDivider;
    s.lastX = x;
    s.lastY = y;
}

void releaseLeft(ViewState& s) { s.dragging = s.draggingDivider = false; }

// The right button drags the selected light (when there is one) parallel to the image plane.
void pressRight(ViewState& s, double x, double y) {
    s.draggingLight = s.light >= 0;
    s.lastX = x;
    s.lastY = y;
}

void moveCursor(ViewState& s, double x, double y, int width, int height) {
    width = std::max(width, 1);
    height = std::max(height, 1);
    if (s.draggingLight) {
        dragLight(s, x - s.lastX, y - s.lastY, height);
    } else if (s.draggingDivider) {
        s.divider = std::clamp(x / width, 0.0, 1.0);
    } else if (s.dragging) {
        // A drag across the whole window turns the view by a half turn.
        float yaw = -float(x - s.lastX) / float(width) * glm::pi<float>();
        float pitch = float(y - s.lastY) / float(height) * glm::pi<float>();
        orbit(s.camera, yaw, pitch);
    }
    s.lastX = x;
    s.lastY = y;
}

} // namespace gl::detail
