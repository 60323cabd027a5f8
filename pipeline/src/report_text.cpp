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

std::string withContents(const std::string& html) {
    std::string body, links;
    size_t from = 0, first = std::string::npos;
    int n = 0;
    for (size_t at = html.find("<h2>"); at != std::string::npos; at = html.find("<h2>", at + 4)) {
        const size_t end = html.find("</h2>", at);
        if (end == std::string::npos) break;
        const std::string id = "s-" + std::to_string(++n);
        if (first == std::string::npos) first = body.size() + (at - from);
        body += html.substr(from, at - from) + "<h2 id=\"" + id + "\">";
        from = at + 4;
        links += "<li><a href=\"#" + id + "\">" + html.substr(at + 4, end - at - 4) + "</a></li>";
    }
    body += html.substr(from);
    if (first == std::string::npos) return html;
    return body.substr(0, first) + "<nav class=\"toc\" id=\"toc\"><b>Contents</b><ol>" + links + "</ol></nav>\n" +
           body.substr(first);
}

std::string themeStyle() { return std::string("<style>\n") + kReportCss + "</style>\n"; }
std::string inspectorScript() { return std::string("<script>\n") + kReportJs + "</script>\n"; }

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

void writePlanes(const std::filesystem::path& file, const std::string& id, int width, int height,
                 const std::vector<Plane>& planes) {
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
    // Each band of kBandRows rows of each plane deflated on its own: the page inflates only the
    // planes it draws, and for a hover only the band under the cursor.
    for (size_t p = 0; p < planes.size(); ++p) {
        js += p ? ",[" : "[";
        for (int y0 = 0; y0 < height; y0 += kBandRows) {
            const size_t first = size_t(y0) * size_t(width);
            const size_t count = size_t(std::min(kBandRows, height - y0)) * size_t(width);
            std::vector<unsigned char> raw(count * 2);
            unsigned char* hi = raw.data();
            unsigned char* lo = hi + count;
            uint16_t prev = 0;
            for (size_t i = 0; i < count; ++i) {
                if (i % size_t(width) == 0) prev = 0; // each row starts from 0: rows decode alike
                const uint16_t v = encodeValue(planes[p].values[first + i], planes[p]);
                const uint16_t d = uint16_t(v - prev);
                prev = v;
                hi[i] = static_cast<unsigned char>(d >> 8);
                lo[i] = static_cast<unsigned char>(d & 0xff);
            }
            uLongf packedSize = compressBound(uLong(raw.size()));
            std::vector<unsigned char> packed(packedSize);
            if (compress2(packed.data(), &packedSize, raw.data(), uLong(raw.size()), 6) != Z_OK)
                core::failEnvironment(file.string() + ": could not compress the inspector's data (out of memory?)");
            js += y0 ? ",\"" : "\"";
            appendBytes(js, packed.data(), packedSize);
            js += '"';
        }
        js += "]";
    }
    js += "]);\n";
    core::writeTextFile(file, js);
}

} // namespace pipeline::report
