#pragma once
// The viewer's key script (`view --keys "2,wait 10,S,A,S"`): key names and waits in frames, parsed
// before any window opens so that a bad script is exit 2 with or without a display.
#include <string>
#include <vector>

namespace gl {

// One step of a script: a key press (key = a GLFW key code, wait = 0) or a wait of `wait` frames
// (key = 0, wait >= 1).
struct KeyStep {
    int key = 0;
    int wait = 0;
    std::string name; // as written in the script, for messages
};

// Parses a comma-separated list of key names (the keys the viewer handles: 1 2 3 A B H S Q Esc,
// letters in either case) and `wait N` items (N frames, 1 to 100000). Throws core::Error (exit 2)
// naming the item, its position and what is allowed.
std::vector<KeyStep> parseKeyScript(const std::string& script);

// The key names parseKeyScript accepts, space-separated (for messages and the HUD's key list).
std::string keyScriptNames();

} // namespace gl
