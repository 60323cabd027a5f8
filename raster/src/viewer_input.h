#pragma once
// The viewer's state and how keys, the mouse and the script's steps change it (no GL calls: the
// window's callbacks and the key script both come through these functions).
#include <string>
#include <vector>

#include "core/scene.h"
#include "core/image.h"
#include "gl/renderer.h"

namespace gl::detail {

// What the display pass shows: a layer and how to encode it (display.frag's uKind).
struct AovView {
    const char* name;
    Layer layer;
    int kind; // 0 colour (sRGB-encoded), 1 normal, 2 depth, 3 object, 4 uv
};
// One entry per core::kAovNames entry, in its order (the names come from there).
constexpr AovView kAovs[] = {
    {core::kAovNames[0], Layer::Color, 0},       {core::kAovNames[1], Layer::Ambient, 0},
    {core::kAovNames[2], Layer::Diffuse, 0},     {core::kAovNames[3], Layer::Specular, 0},
    {core::kAovNames[4], Layer::Emission, 0},    {core::kAovNames[5], Layer::NormalDepth, 1},
    {core::kAovNames[6], Layer::NormalDepth, 2}, {core::kAovNames[7], Layer::Object, 3},
    {core::kAovNames[8], Layer::Uv, 4},
};
constexpr int kAovCount = int(sizeof kAovs / sizeof kAovs[0]);
static_assert(kAovCount == int(sizeof core::kAovNames / sizeof core::kAovNames[0]), "one view per AOV layer");

// What key C shows of the live reference.
enum class Compare { Off, Split, Flicker, Difference };
constexpr const char* kCompareNames[] = {"off", "split", "flicker", "difference"};
// Flicker alternates raster and reference every this many frames.
constexpr int kFlickerFrames = 30;

struct ViewState {
    core::Camera camera;
    core::ShadingMode shading = core::ShadingMode::Phong;
    core::SpecularModel specularModel = core::SpecularModel::Phong;
    int aov = 0;
    bool dragging = false;
    bool draggingDivider = false;
    double lastX = 0, lastY = 0;
    bool screenshotRequested = false;
    bool showKeys = false;
    bool wireframe = false;
    bool dots = false;
    bool quit = false;
    float shininessScale = 1;   // every material's shininess times this ([ halves, ] doubles)
    int tessellation = 0;       // the generated shapes' tessellation level (+ and -, tessellation.h)
    int light = -1;             // the light right-drag moves (Tab: the next point or spot light)
    bool draggingLight = false;
    std::vector<glm::vec3> lightPositions; // world space, one per scene light (only point/spot used)
    std::vector<core::LightType> lightTypes;
    int version = 0;            // counts the changes to shininess, tessellation and lights
    Compare compare = Compare::Off;
    bool referenceExact = true; // false: the reference renders the raster's mode (its ray twin)
    double divider = 0.5;       // the split's divider as a fraction of the window's width
};

// Where the split's divider is drawn: the column of the window's width * fraction.
int dividerColumn(double divider, int width);
// The light after `from` (cyclically) that right-drag can move, -1 when there is none.
int nextMovableLight(const ViewState& s, int from);
// One key press, from the keyboard or the script (viewer_keys.cpp lists the keys a script may name).
void applyKey(ViewState& s, int key);
// The left button at window position (x, y) (pixels, top-left origin) in a window `width` wide:
// within 4 pixels of the split's divider it grabs the divider, elsewhere it starts an orbit.
void pressLeft(ViewState& s, double x, double y, int width);
void releaseLeft(ViewState& s);
// The right button drags the selected light (when there is one) parallel to the image plane.
void pressRight(ViewState& s, double x, double y);
// The cursor at (x, y) in a width x height window: moves what the pressed button holds.
void moveCursor(ViewState& s, double x, double y, int width, int height);

} // namespace gl::detail
