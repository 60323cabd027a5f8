// Parsing the viewer's key script: names to GLFW key codes, `wait N` to frame counts.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "gl/viewer_keys.h"

#include <cctype>
#include <charconv>

#include "core/error.h"

namespace gl {
namespace {

struct KeyName {
    const char* name;
    int key;
};
// Every key the viewer acts on (viewer.cpp's applyKey); a script naming another is refused.
constexpr KeyName kKeys[] = {
    {"1", GLFW_KEY_1}, {"2", GLFW_KEY_2}, {"3", GLFW_KEY_3}, {"A", GLFW_KEY_A},      {"B", GLFW_KEY_B},
    {"H", GLFW_KEY_H}, {"S", GLFW_KEY_S}, {"C", GLFW_KEY_C}, {"E", GLFW_KEY_E},      {"W", GLFW_KEY_W}, {"V", GLFW_KEY_V},
    {"[", GLFW_KEY_LEFT_BRACKET}, {"]", GLFW_KEY_RIGHT_BRACKET}, {"+", GLFW_KEY_KP_ADD}, {"=", GLFW_KEY_EQUAL}, {"-", GLFW_KEY_KP_SUBTRACT},
    {"Tab", GLFW_KEY_TAB}, {"Q", GLFW_KEY_Q},
    {"Esc", GLFW_KEY_ESCAPE},
};
constexpr int kMaxWait = 100000;

std::string trim(const std::string& s) {
    size_t b = 0, e = s.size();
    while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
    while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
    return s.substr(b, e - b);
}

bool sameIgnoringCase(const std::string& a, const char* b) {
    size_t i = 0;
    for (; i < a.size() && b[i]; ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return i == a.size() && !b[i];
}

// A whole number in [lo, hi] and nothing else, or false.
bool parseInt(const std::string& text, int lo, int hi, int& value) {
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    return !text.empty() && ec == std::errc() && end == text.data() + text.size() && value >= lo && value <= hi;
}

// Quoted for a message, cut so that a long item cannot make a long line.
// Control characters become '?' so that the message stays one line.
std::string quoted(const std::string& s) {
    std::string out = s.size() > 40 ? s.substr(0, 40) + "..." : s;
    for (char& c : out)
        if (std::iscntrl(static_cast<unsigned char>(c))) c = '?';
    std::string q = "'"; // built with append: GCC 12 -Wrestrict misfires on "'" + s + "'"
    q.append(out);
    q.push_back('\'');
    return q;
}

} // namespace

std::string keyScriptNames() {
    std::string out;
    for (const KeyName& k : kKeys) {
        if (!out.empty()) out.push_back(' ');
        out.append(k.name);
    }
    return out;
}

std::vector<KeyStep> parseKeyScript(const std::string& script) {
    std::vector<KeyStep> steps;
    size_t start = 0;
    for (int index = 1;; ++index) {
        size_t comma = script.find(',', start);
        std::string item = trim(script.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        std::string where = "--keys item " + std::to_string(index);
        if (item.empty())
            core::fail(where + " is empty (items are separated by one comma: \"2,wait 10,S\")");
        KeyStep step;
        step.name = item;
        if (item.size() >= 4 && sameIgnoringCase(item.substr(0, 4), "wait")) {
            int frames = 0;
            if (!parseInt(trim(item.substr(4)), 1, kMaxWait, frames))
                core::fail(where + " " + quoted(item) + ": a wait is 'wait N' with N a whole number of frames, 1 to " +
                           std::to_string(kMaxWait));
            step.wait = frames;
        } else if ((item.size() >= 4 && sameIgnoringCase(item.substr(0, 4), "drag")) ||
                   (item.size() >= 5 && sameIgnoringCase(item.substr(0, 5), "rdrag"))) {
            step.right = item[0] == 'r' || item[0] == 'R';
            std::vector<std::string> words;
            std::string rest = item.substr(step.right ? 5 : 4);
            for (size_t b = 0; b < rest.size();) {
                while (b < rest.size() && rest[b] == ' ') ++b;
                size_t e = rest.find(' ', b);
                if (b < rest.size()) words.push_back(rest.substr(b, e == std::string::npos ? std::string::npos : e - b));
                b = e == std::string::npos ? rest.size() : e;
            }
            int v[4] = {0, 0, 0, 0};
            bool ok = words.size() == 4;
            for (size_t i = 0; ok && i < 4; ++i) ok = parseInt(words[i], 0, kMaxWait, v[i]);
            if (!ok)
                core::fail(where + " " + quoted(item) + ": a drag is 'drag X0 Y0 X1 Y1' (or rdrag) in whole window pixels, 0 to " +
                           std::to_string(kMaxWait));
            step.drag = true;
            step.from[0] = v[0];
            step.from[1] = v[1];
            step.to[0] = v[2];
            step.to[1] = v[3];
        } else if (sameIgnoringCase(item, "sync")) {
            step.sync = true;
        } else {
            for (const KeyName& k : kKeys)
                if (sameIgnoringCase(item, k.name)) step.key = k.key;
            if (step.key == 0)
                core::fail(where + " " + quoted(item) + ": not a key the viewer handles (" + keyScriptNames() +
                           ", or wait N, drag X0 Y0 X1 Y1, rdrag X0 Y0 X1 Y1, sync)");
        }
        steps.push_back(step);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return steps;
}

} // namespace gl
