#pragma once
// Text made safe inside an HTML or XML element or a quoted attribute: the reports of diff and
// bench and compare's JUnit XML all escape with this.
#include <string>
#include <string_view>

namespace core {

// < > & " ' as entities; a control character other than tab, newline and carriage return (which
// XML 1.0 does not allow at all) as '?'.
inline std::string escapeMarkup(std::string_view s) {
    std::string out;
    out.reserve(s.size());
    for (char c : s) {
        switch (c) {
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '&': out += "&amp;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&#39;"; break;
        default: out += (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') ? '?' : c;
        }
    }
    return out;
}

} // namespace core
