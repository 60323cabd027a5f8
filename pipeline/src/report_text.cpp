// The reports' shared text: escaping, number formatting, the embedded theme and inspector, and the
// inspector's compact image data (half floats, row-differenced, byte-split, deflated, raw bytes).
#include "report_text.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include <glm/gtc/packing.hpp>
#include <zlib.h>

#include "core/error.h"
#include "core/image.h"
#include "core/markup.h"
#include "core/output_file.h"
#include "report_assets.h" // generated from pipeline/report/ (pipeline/CMakeLists.txt)

namespace pipeline::report {

std::string htmlEscape(const std::string& s) { return core::escapeMarkup(s); }

std::string jsString(const std::string& s) {
    std::string out(1, '"');
    for (size_t i = 0; i < s.size(); ++i) {
        unsigned char c = static_cast<unsigned char>(s[i]);
        if (c == '"' || c == '\\') {
            out += '\\';
            out += char(c);
        } else if (c == '<' || c == '>') {
            out += c == '<' ? "\\u003c" : "\\u003e"; // no "</script>" or "<!--" can end or bend a script
        } else if (c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            out += buf;
        } else {
            out += char(c);
        }
    }
    out += '"';
    return out;
}

std::string jsonForScript(std::string json) {
    for (size_t at = json.find('<'); at != std::string::npos; at = json.find('<', at + 6)) json.replace(at, 1, "\\u003c");
    return json;
}

std::string withContents(const std::string& html) {
    std::string body, links;
    size_t from = 0, first = std::string::npos;
    int n = 0;
    for (size_t at = html.find("<h2"); at != std::string::npos; at = html.find("<h2", at + 3)) {
        const size_t open = html.find('>', at), end = html.find("</h2>", at);
        if (open == std::string::npos || end == std::string::npos) break;
        std::string id;
        const std::string attrs = html.substr(at + 3, open - at - 3);
        if (attrs.empty()) id = "s-" + std::to_string(++n);
        else if (attrs.rfind(" id=\"", 0) == 0 && attrs.back() == '"') id = attrs.substr(5, attrs.size() - 6);
        else continue; // another tag starting "<h2" or other attributes: no entry
        if (first == std::string::npos) first = body.size() + (at - from);
        body += html.substr(from, at - from) + "<h2 id=\"" + id + "\">";
        from = open + 1;
        links += "<li><a href=\"#" + id + "\">" + html.substr(open + 1, end - open - 1) + "</a></li>";
    }
    body += html.substr(from);
    if (first == std::string::npos) return html;
    return body.substr(0, first) + "<nav class=\"toc\" id=\"toc\"><b>Contents</b><ol>" + links + "</ol></nav>\n" +
           body.substr(first);
}

std::string themeStyle() { return std::string("<style>\n") + kReportCss + "</style>\n"; }
std::string inspectorScript() { return std::string("<script>\n") + kReportJs + "</script>\n"; }

std::string inspectorPanel(const std::string& noteHtml) {
    return std::string("<h2 id=\"inspector\">Inspector</h2>\n<div id=\"sd-inspector\"><div class=\"controls\">"
         "<label>A <select id=\"sd-a\"></select></label><label>B <select id=\"sd-b\"></select></label>"
         "<span><button data-mode=\"flicker\">flicker</button><button data-mode=\"swipe\">swipe</button>"
         "<button data-mode=\"side\">side by side</button></span>"
         "<button id=\"sd-flip\" title=\"key f or space\">A/B (f)</button>"
         "<label><input type=\"checkbox\" id=\"sd-timed\"> timed (0.5 s)</label>"
         "<label id=\"sd-swipe-label\" class=\"hidden\">swipe line (A left, B right) <input type=\"range\" id=\"sd-swipe\" "
         "min=\"0\" max=\"1000\" value=\"500\" aria-label=\"swipe line position: A left of it, B right of it\"></label>"
         "<label>exposure <input type=\"range\" id=\"sd-exposure\" min=\"-8\" max=\"8\" step=\"0.5\" value=\"0\"> "
         "<span id=\"sd-exposure-label\">+0 EV</span></label>"
         "<span><button id=\"sd-zoom-out\">&minus;</button><button id=\"sd-zoom-in\">+</button>"
         "<button id=\"sd-one\">1:1</button><button id=\"sd-fit\">fit</button></span> <span id=\"sd-zoom\" class=\"dim\"></span>"
         "</div>\n<div class=\"stage\" id=\"sd-stage\"><canvas id=\"sd-cv-a\" width=\"800\" height=\"600\"></canvas>"
         "<canvas id=\"sd-cv-b\" width=\"400\" height=\"300\" class=\"hidden\"></canvas></div>\n"
         "<p class=\"dim\"><span id=\"sd-shown\"></span>. Wheel: zoom at the cursor; drag: pan; hover: values. "
         "<span id=\"sd-coord\"></span></p><table id=\"sd-readout\"></table>\n") +
           noteHtml + "</div>\n";
}

std::string halfFloatPrecisionHtml() {
    return "stored as half floats rounded to nearest: off by at most 0.05% (2<sup>&minus;11</sup>) of the value, or "
           "3&times;10<sup>&minus;8</sup> (2<sup>&minus;25</sup>), whichever is larger (below 6.1&times;10<sup>&minus;5</sup> "
           "halves are subnormal, 6&times;10<sup>&minus;8</sup> apart); from 65520 on they read inf (the largest half is "
           "65504).";
}

namespace {

// Bytes as the text of a JavaScript string literal in a file the page loads with charset
// x-user-defined, which maps byte b to code point b (below 0x80) or 0xF700 + b: only '"', '\\',
// line ends and '<' (none may stay in a data script, as in the page's own scripts) are escaped.
void appendBytes(std::string& js, const unsigned char* data, size_t n) {
    for (size_t i = 0; i < n; ++i) {
        const char c = char(data[i]);
        switch (c) {
        case '"': js += "\\\""; break;
        case '\\': js += "\\\\"; break;
        case '\n': js += "\\n"; break;
        case '\r': js += "\\r"; break;
        case '<': js += "\\x3c"; break;
        default: js += c;
        }
    }
}

uint16_t encodeValue(float v, const Plane& plane) {
    if (plane.integer) return uint16_t(std::clamp(v, 0.0f, 65535.0f));
    const uint16_t h = glm::packHalf1x16(v); // NaN stays NaN, beyond 65504 becomes infinity
    const int drop = 10 - std::clamp(plane.mantissaBits, 0, 10);
    if (drop == 0 || (h & 0x7c00) == 0x7c00) return h;
    // Rounded to nearest on the bit pattern: a carry into the exponent is the next power of two.
    const uint32_t magnitude = ((uint32_t(h & 0x7fff) + (1u << (drop - 1))) >> drop) << drop;
    return uint16_t((h & 0x8000) | std::min<uint32_t>(magnitude, 0x7c00));
}

} // namespace

std::string planesScript(const std::string& id, int width, int height, const std::vector<Plane>& planes) {
    std::string js = "SD.put(";
    js += jsString(id);
    js += ",";
    js += std::to_string(width);
    js += ",";
    js += std::to_string(height);
    js += ",";
    js += std::to_string(kBandRows);
    js += ",[";
    for (size_t p = 0; p < planes.size(); ++p) {
        if (p) js += ",";
        js += jsString(planes[p].name);
    }
    js += "],[";
    for (size_t p = 0; p < planes.size(); ++p) {
        if (p) js += ",";
        js += planes[p].integer ? "1" : "0";
    }
    js += "],[";
    // Each plane's stored values; a plane whose values equal an earlier one's (specular R, G and B
    // under white lights, the zero emission layers) is written as that plane's index.
    std::vector<std::vector<uint16_t>> encoded(planes.size());
    for (size_t p = 0; p < planes.size(); ++p) {
        encoded[p].resize(planes[p].values.size());
        for (size_t i = 0; i < encoded[p].size(); ++i) encoded[p][i] = encodeValue(planes[p].values[i], planes[p]);
    }
    // Each band of kBandRows rows of each plane deflated on its own: the page inflates only the
    // planes it draws, and for a hover only the band under the cursor.
    for (size_t p = 0; p < planes.size(); ++p) {
        if (p) js += ",";
        size_t same = 0;
        while (same < p && !(planes[same].integer == planes[p].integer && encoded[same] == encoded[p])) ++same;
        if (same < p) {
            js += std::to_string(same);
            continue;
        }
        js += "[";
        for (int y0 = 0; y0 < height; y0 += kBandRows) {
            const size_t first = size_t(y0) * size_t(width);
            const size_t count = size_t(std::min(kBandRows, height - y0)) * size_t(width);
            std::vector<unsigned char> raw(count * 2);
            unsigned char* hi = raw.data();
            unsigned char* lo = hi + count;
            uint16_t prev = 0;
            for (size_t i = 0; i < count; ++i) {
                if (i % size_t(width) == 0) prev = 0; // each row starts from 0: rows decode alike
                const uint16_t v = encoded[p][first + i];
                const uint16_t d = uint16_t(v - prev);
                prev = v;
                hi[i] = static_cast<unsigned char>(d >> 8);
                lo[i] = static_cast<unsigned char>(d & 0xff);
            }
            uLongf packedSize = compressBound(uLong(raw.size()));
            std::vector<unsigned char> packed(packedSize);
            if (compress2(packed.data(), &packedSize, raw.data(), uLong(raw.size()), 6) != Z_OK)
                core::failEnvironment(id + ": could not compress the inspector's data (out of memory?)");
            js += y0 ? ",\"" : "\"";
            appendBytes(js, packed.data(), packedSize);
            js += '"';
        }
        js += "]";
    }
    js += "]);\n";
    return js;
}

void writePlanes(const std::filesystem::path& file, const std::string& id, int width, int height,
                 const std::vector<Plane>& planes) {
    core::writeTextFile(file, planesScript(id, width, height, planes));
}

bool colourFromLayers(const core::Frame& f, glm::vec3& background) {
    const size_t n = f.pixelCount();
    for (const auto* layer : {&f.ambient, &f.diffuse, &f.specular, &f.emission})
        if (layer->size() != n) return false;
    if (f.object.size() != n || f.color.size() != n) return false;
    bool seen = false;
    const auto half = [](float v) { return double(glm::unpackHalf1x16(glm::packHalf1x16(v))); };
    for (size_t i = 0; i < n; ++i) {
        const glm::vec3 c(f.color[i]);
        if (f.object[i] == 0) {
            if (!seen) background = c;
            seen = true;
            if (c != background) return false;
            continue;
        }
        for (int k = 0; k < 3; ++k) {
            const double sum = half(f.ambient[i][k]) + half(f.diffuse[i][k]) + half(f.specular[i][k]) + half(f.emission[i][k]);
            if (!(std::fabs(sum - double(c[k])) <= std::ldexp(std::fabs(double(c[k])), -11) + std::ldexp(1.0, -25))) return false;
        }
    }
    if (!seen) background = glm::vec3(0);
    return true;
}

std::vector<Plane> framePlanes(const core::Frame& f, bool derived) {
    std::vector<Plane> planes;
    const char* rgb[3] = {"R", "G", "B"};
    const size_t n = f.pixelCount();
    for (int c = 0; c < 3 && !derived; ++c) {
        Plane p{std::string("color.") + rgb[c], std::vector<float>(n), false};
        for (size_t i = 0; i < n; ++i) p.values[i] = f.color[i][c];
        planes.push_back(std::move(p));
    }
    const std::pair<const char*, const std::vector<glm::vec3>*> layers[] = {
        {"ambient", &f.ambient}, {"diffuse", &f.diffuse}, {"specular", &f.specular}, {"emission", &f.emission}};
    for (const auto& [name, layer] : layers) {
        if (layer->size() != n) continue;
        for (int c = 0; c < 3; ++c) {
            Plane p{std::string(name) + "." + rgb[c], std::vector<float>(n), false};
            for (size_t i = 0; i < n; ++i) p.values[i] = (*layer)[i][c];
            planes.push_back(std::move(p));
        }
    }
    if (f.depth.size() == n) planes.push_back({"depth", f.depth, false});
    if (f.object.size() == n) {
        Plane p{"object", std::vector<float>(n), true};
        for (size_t i = 0; i < n; ++i) p.values[i] = float(f.object[i]);
        planes.push_back(std::move(p));
    }
    return planes;
}

} // namespace pipeline::report
