#pragma once
// What the diff and bench reports share: HTML escaping, number formatting, the report's theme and
// inspector (pipeline/report/*, embedded at build time) and the inspector's compact image data.
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "core/format.h"

namespace core {
struct Frame;
}

namespace pipeline::report {

// &, <, >, " and ' as entities: safe in text and in single- or double-quoted attributes.
std::string htmlEscape(const std::string& s);
// printf of one number ("%.4f"): the project's one formatter.
using core::fmt;
// A string as a JSON/JavaScript string literal (quotes included; '<' and '>' written as \u003c and
// \u003e, so no "</script>" or "<!--" in it can end or bend the script that holds it).
std::string jsString(const std::string& s);
// JSON text for inside a <script>: every '<' written \u003c (no "</script>" or "<!--" in it; in
// JSON a '<' can only stand in a string, where \u003c is the same character).
std::string jsonForScript(std::string json);

// The page with a contents list before its first <h2>: every plain "<h2>" gets id "s-N" and a
// link, an <h2 id="X"> a link to #X (the bench report; the diff report writes its own).
std::string withContents(const std::string& html);

// The shared style sheet and the inspector script, as <style> and <script> elements.
std::string themeStyle();
std::string inspectorScript();
// The inspector's panel (its controls, canvases and readout) under <h2 id="inspector">, with
// `noteHtml` (markup) under the readout; the page then calls SD.init(meta) (pipeline/report/report.js).
std::string inspectorPanel(const std::string& noteHtml);
// The inspector's precision, one sentence for every report that stores half floats (framePlanes):
// how far a value read on the page may be from the stored one, and where halves read inf.
std::string halfFloatPrecisionHtml();

// One float plane of an image (width * height values, row 0 = top) for the inspector.
struct Plane {
    std::string name;                // "color.R", "specular.G", "depth", "object", "flip", ...
    std::vector<float> values;
    bool integer = false;            // object ids: stored exactly as 16-bit integers (clamped)
    int mantissaBits = 10;           // a half's 10, or fewer: rounded to nearest, 2^-(bits+1) of the value
};

// Rows per separately deflated band of a plane.
inline constexpr int kBandRows = 64;

// Writes FILE (a .js the page loads with <script src charset="x-user-defined">, which file://
// allows where fetch() is refused): `SD.put(id, width, height, bandRows, [names], [integer flags],
// [["bytes", ...] or the index of an earlier plane of the same values, ...])`. Each plane is stored
// as IEEE half floats (integers: uint16), differenced
// along the row, and cut into bands of bandRows rows; each band is split into high and low byte
// halves and deflated (zlib) on its own; its bytes are the string's characters (x-user-defined
// gives byte b back as code point b or 0xF700 + b; only '"', '\\', line ends and '<' are escaped).
// The page inflates a plane with DecompressionStream when it draws it, and for a hover only the
// band under the cursor. Errors: exit 3 as writeTextFile.
void writePlanes(const std::filesystem::path& file, const std::string& id, int width, int height,
                 const std::vector<Plane>& planes);
// The text of that SD.put(...) call and its line end: a file may hold several (the bench's per job).
std::string planesScript(const std::string& id, int width, int height, const std::vector<Plane>& planes);

// Whether a frame's colour is what the inspector derives from the half-float layers it stores:
// ambient + diffuse + specular + emission on every object pixel, one background colour on every
// background pixel, to 2^-11 of the value plus 2^-25 (a stored half's rounding) at every pixel.
// Then the colour planes are left out of the data (they were 40% of it); `background` gets the colour.
bool colourFromLayers(const core::Frame& f, glm::vec3& background);
// The planes the inspector shows for a rendered frame: colour (unless `derived`: colourFromLayers),
// the four component layers (RGB), depth and object id.
std::vector<Plane> framePlanes(const core::Frame& f, bool derived);

} // namespace pipeline::report
