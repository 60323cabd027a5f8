// Verdict conditions: "METRIC OP NUMBER" parsed, read from a report and judged.
#include "cmp/condition.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "core/error.h"

namespace cmp {

namespace {

std::string trim(const std::string& s) {
    size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

// A finite number: the whole text, strtod's syntax, no NaN or inf.
bool parseNumber(const std::string& text, double& out) {
    std::string t = trim(text);
    if (t.empty()) return false;
    char* end = nullptr;
    out = std::strtod(t.c_str(), &end);
    return end == t.c_str() + t.size() && std::isfinite(out);
}

const char* opText(ConditionOp op) {
    switch (op) {
    case ConditionOp::Greater: return ">";
    case ConditionOp::GreaterEqual: return ">=";
    case ConditionOp::Less: return "<";
    case ConditionOp::LessEqual: return "<=";
    }
    return "?";
}

std::string numberText(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

} // namespace

const std::vector<std::string>& conditionMetrics() {
    static const std::vector<std::string> names = {
        "mae", "rmse", "psnr", "max_abs", "ssim", "flip", "hdr_flip", "p99", "p999", "over(T)",
        "specular_loss", "diffuse_loss", "highlights_missed", "coverage_mismatch", "coverage_silhouette",
        "coverage_interior"};
    return names;
}

std::string Condition::name() const { return metric == "over" ? "over(" + numberText(argument) + ")" : metric; }

Condition parseCondition(const std::string& textIn, bool fail, const std::string& option) {
    const std::string text = trim(textIn);
    auto bad = [&](const std::string& why) -> Condition {
        core::fail(option + " '" + text + "': " + why);
    };
    // The operator: the first of < > (with an optional =).
    size_t at = text.find_first_of("<>");
    if (at == std::string::npos) return bad("no operator (write METRIC OP NUMBER, OP one of > >= < <=)");
    Condition c;
    c.fail = fail;
    c.text = text;
    bool orEqual = at + 1 < text.size() && text[at + 1] == '=';
    c.op = text[at] == '>' ? (orEqual ? ConditionOp::GreaterEqual : ConditionOp::Greater)
                           : (orEqual ? ConditionOp::LessEqual : ConditionOp::Less);
    std::string lhs = trim(text.substr(0, at)), rhs = trim(text.substr(at + (orEqual ? 2 : 1)));
    if (rhs.find_first_of("<>=") != std::string::npos) return bad("more than one operator");
    if (size_t colon = lhs.find(':'); colon != std::string::npos) {
        c.scope = trim(lhs.substr(0, colon));
        lhs = trim(lhs.substr(colon + 1));
        if (c.scope.empty()) return bad("nothing before ':' (write NAME: METRIC OP NUMBER)");
    }
    if (!parseNumber(rhs, c.limit)) return bad("'" + rhs + "' is not a finite number");
    if (lhs.rfind("over(", 0) == 0 || lhs.rfind("over ", 0) == 0) {
        size_t open = lhs.find('('), close = lhs.rfind(')');
        if (open == std::string::npos || close != lhs.size() - 1 || close < open)
            return bad("write over(T) with T a number");
        if (!parseNumber(lhs.substr(open + 1, close - open - 1), c.argument) || c.argument < 0)
            return bad("over(T): T must be a finite number >= 0");
        c.metric = "over";
    } else {
        c.metric = lhs;
        bool known = false;
        for (const std::string& m : conditionMetrics()) known |= m == lhs && m != "over(T)";
        if (!known) {
            std::string list;
            for (const std::string& m : conditionMetrics()) list += (list.empty() ? "" : ", ") + m;
            return bad(lhs.empty() ? "no metric before the operator (allowed: " + list + ")"
                                   : "unknown metric '" + lhs + "' (allowed: " + list + ")");
        }
    }
    return c;
}

Condition thresholdCondition(Metric metric, double limit, bool fail) {
    Condition c;
    c.metric = toString(metric);
    c.op = higherIsBetter(metric) ? ConditionOp::Less : ConditionOp::Greater;
    c.limit = limit;
    c.fail = fail;
    c.text = c.metric + " " + opText(c.op) + " " + numberText(limit);
    return c;
}

std::optional<double> conditionValue(const Report& report, const Condition& c) {
    const std::string& m = c.metric;
    // An empty mask (an object with no pixel, a mask that keeps none) defines no metric of the
    // pixels: NaN, so the condition fails, whether or not --metric asked for it. A layer loss
    // still needs its layer in both images.
    if (report.metrics.pixels == 0 && m.rfind("coverage", 0) != 0) {
        const bool layerMissing = ((m == "specular_loss" || m == "highlights_missed") && !report.specular) ||
                                  (m == "diffuse_loss" && !report.diffuse) || (m == "hdr_flip" && !report.hdrFlip);
        if (!layerMissing) return std::numeric_limits<double>::quiet_NaN();
    }
    for (Metric metric : allMetrics())
        if (m == toString(metric)) return report.metrics.get(metric);
    if (m == "hdr_flip") return report.hdrFlip ? std::optional(report.hdrFlip->mean) : std::nullopt;
    if (m == "p99") return report.pixelErrors.percentile(99);
    if (m == "p999") return report.pixelErrors.percentile(99.9);
    if (m == "over") return report.pixelErrors.fractionOver(c.argument);
    if (m == "specular_loss") return report.specular ? std::optional(report.specular->loss) : std::nullopt;
    if (m == "diffuse_loss") return report.diffuse ? std::optional(report.diffuse->loss) : std::nullopt;
    if (m == "highlights_missed")
        return report.specular ? std::optional(double(report.specular->highlightsMissed)) : std::nullopt;
    // Coverage needs object ids in both images; without them the counts say nothing.
    if (!report.coverage.fromObjectIds) return std::nullopt;
    if (m == "coverage_mismatch") return double(report.coverageMismatch);
    if (m == "coverage_silhouette") return double(report.coverage.silhouette);
    if (m == "coverage_interior") return double(report.coverage.interior);
    return std::nullopt;
}

namespace {

std::string missingWhy(const std::string& m) {
    if (m == "specular_loss" || m == "highlights_missed") return "needs a specular layer in both images";
    if (m == "diffuse_loss") return "needs a diffuse layer in both images";
    if (m == "hdr_flip") return "hdr_flip was not computed (linear inputs above 1, or --hdr on)";
    if (m.rfind("coverage", 0) == 0) return "needs an object.id layer in both images";
    return "was not computed (see --metric)";
}

} // namespace

Judgement judge(const Report& report, const std::vector<Condition>& conditions, const std::string& context) {
    Judgement j;
    if (conditions.empty()) return j;
    j.verdict = Verdict::Pass;
    for (const Condition& c : conditions) {
        std::optional<double> v = conditionValue(report, c);
        if (!v)
            core::fail(std::string(c.fail ? "--fail-on" : "--warn-on") + " '" + c.text + "'" +
                       (context.empty() ? "" : " (" + context + ")") + ": " + c.name() + " " + missingWhy(c.metric));
        ConditionResult r;
        r.condition = c;
        r.value = *v;
        switch (c.op) {
        case ConditionOp::Greater: r.triggered = *v > c.limit; break;
        case ConditionOp::GreaterEqual: r.triggered = *v >= c.limit; break;
        case ConditionOp::Less: r.triggered = *v < c.limit; break;
        case ConditionOp::LessEqual: r.triggered = *v <= c.limit; break;
        }
        if (std::isnan(*v)) r.triggered = true; // a number that cannot be trusted fails its condition
        if (r.triggered) j.verdict = c.fail ? Verdict::Fail : (j.verdict == Verdict::Fail ? Verdict::Fail : Verdict::Warn);
        j.results.push_back(std::move(r));
    }
    return j;
}

void checkSingleComparisonConditions(const std::vector<Condition>& conditions, CompareOptions::Hdr hdr,
                                     const std::string& failName, const std::string& warnName,
                                     const std::string& hdrOff) {
    for (const Condition& c : conditions) {
        const std::string what = (c.fail ? failName : warnName) + " '" + c.text + "'";
        if (!c.scope.empty()) core::fail(what + ": compare makes one comparison, a 'NAME:' scope is for diff and --batch");
        if (c.metric == "hdr_flip" && hdr == CompareOptions::Hdr::Off) core::fail(what + ": hdr_flip is off (" + hdrOff + ")");
    }
}

} // namespace cmp
