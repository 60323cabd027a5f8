// The bench's model: a results row and its cells, which columns are timings, and the peak-loss
// model the report and the physics test compare against (docs/bench.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "pipeline/bench.h"

namespace pipeline {

const BenchValue* BenchRow::find(const std::string& column) const {
    for (const auto& [k, v] : cells)
        if (k == column) return &v;
    return nullptr;
}

std::optional<double> BenchRow::number(const std::string& column) const {
    const BenchValue* v = find(column);
    if (v && std::holds_alternative<double>(*v)) return std::get<double>(*v);
    if (v && std::holds_alternative<std::string>(*v)) {
        const std::string& s = std::get<std::string>(*v);
        char* end = nullptr;
        double d = std::strtod(s.c_str(), &end);
        if (!s.empty() && end && *end == '\0') return d;
    }
    return std::nullopt;
}

std::string BenchRow::text(const std::string& column) const {
    const BenchValue* v = find(column);
    if (!v || std::holds_alternative<std::monostate>(*v)) return "";
    if (std::holds_alternative<std::string>(*v)) return std::get<std::string>(*v);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", std::get<double>(*v));
    return buf;
}

void BenchRow::set(const std::string& column, BenchValue value) {
    for (auto& [k, v] : cells)
        if (k == column) {
            v = std::move(value);
            return;
        }
    cells.emplace_back(column, std::move(value));
}

bool isTimingColumn(const std::string& column) {
    static const std::set<std::string> kTiming = {"ray_mrays_s", "ray_phong_mrays_s", "ray_ms", "raster_ms", "job_s"};
    return kTiming.count(column) != 0;
}

double predictedPeakLoss(double shininess, double deltaRadians, int angleFactor) {
    double c = std::cos(angleFactor * deltaRadians / 2);
    return c <= 0 ? 1.0 : 1 - std::pow(c, shininess);
}

double boundPeakLoss(double shininess, double du, double dv, int angleFactor) {
    double rho = std::sqrt(du * du + dv * dv) / 2;
    double c = std::cos(angleFactor * rho);
    return c <= 0 ? 1.0 : 1 - std::pow(c, shininess);
}

} // namespace pipeline
