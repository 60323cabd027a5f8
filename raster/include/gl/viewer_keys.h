#pragma once
// The viewer's key script (`view --keys "2,wait 10,S,A,S"`): key names and waits in frames, parsed
// before any window opens so that a bad script is exit 2 with or without a display.
#include <string>
#include <vector>

namespace gl {

// One step of a script: a key press (key = a GLFW key code), a wait of `wait` frames (>= 1), a
// left-button drag from (from[0], from[1]) to (to[0], to[1]) in window pixels (top-left origin),
// or a sync (wait until the live reference of the current view is complete).
struct KeyStep {
    int key = 0;
    int wait = 0;
    bool drag = false;
    bool right = false; // a right-button drag (`rdrag`): moves the selected light
    double from[2] = {0, 0}, to[2] = {0, 0};
    bool sync = false;
    std::string name; // as written in the script, for messages
};

// Parses a comma-separated list of key names (the keys the viewer handles, keyScriptNames(),
// letters in either case), `wait N` items (N frames, 1 to 100000), `drag X0 Y0 X1 Y1` or `rdrag ...`
// (left or right button; whole pixels, 0 to 100000) and `sync`. Throws core::Error (exit 2) naming the item, its position and
// what is allowed.
std::vector<KeyStep> parseKeyScript(const std::string& script);

// The key names parseKeyScript accepts, space-separated (for messages and the HUD's key list).
std::string keyScriptNames();

} // namespace gl
