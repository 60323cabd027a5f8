#pragma once
// One number as text through a printf format ("%.4g", "%.2f dB"): the reports and summaries of
// compare, diff and bench all format their figures with this.
#include <cstdio>
#include <string>

namespace core {

inline std::string fmt(const char* printfFormat, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, printfFormat, v);
    return buf;
}

} // namespace core
