// JUnit XML of judged comparisons: testcases with metric properties, failures and skips.
#include "cmp/junit.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/markup.h"

namespace cmp {

namespace {

using core::escapeMarkup;

std::string num(double v) {
    if (std::isnan(v)) return "nan";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

std::string conditionLine(const ConditionResult& r) {
    return std::string(r.condition.fail ? "fail-on " : "warn-on ") + r.condition.text + ": " + r.condition.name() +
           " = " + num(r.value) + (r.triggered ? (r.condition.fail ? " FAILED" : " WARNED") : " ok");
}

} // namespace

std::string junitXml(const std::string& suite, const std::vector<JunitCase>& cases) {
    size_t failures = 0, skipped = 0;
    for (const JunitCase& c : cases) {
        failures += c.judgement->verdict == Verdict::Fail;
        skipped += c.judgement->verdict == Verdict::None;
    }
    // One <testsuite> per comparison: JUnit puts <properties> (the metrics) on a suite, not a case.
    std::ostringstream x;
    x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    x << "<testsuites name=\"" << escapeMarkup(suite) << "\" tests=\"" << cases.size() << "\" failures=\"" << failures
      << "\" errors=\"0\" skipped=\"" << skipped << "\">\n";
    for (const JunitCase& c : cases) {
        const Report& r = *c.report;
        const Judgement& j = *c.judgement;
        const bool failed = j.verdict == Verdict::Fail, none = j.verdict == Verdict::None;
        x << "  <testsuite name=\"" << escapeMarkup(suite + ": " + c.name) << "\" tests=\"1\" failures=\"" << int(failed)
          << "\" errors=\"0\" skipped=\"" << int(none) << "\">\n";
        x << "    <properties>\n";
        for (Metric m : allMetrics())
            if (auto v = r.metrics.get(m)) x << "      <property name=\"" << toString(m) << "\" value=\"" << num(*v) << "\"/>\n";
        if (r.hdrFlip) x << "      <property name=\"hdr_flip\" value=\"" << num(r.hdrFlip->mean) << "\"/>\n";
        if (r.specular) x << "      <property name=\"specular_loss\" value=\"" << num(r.specular->loss) << "\"/>\n";
        x << "      <property name=\"verdict\" value=\"" << toString(j.verdict) << "\"/>\n";
        x << "    </properties>\n";
        x << "    <testcase name=\"" << escapeMarkup(c.name) << "\" classname=\"shadediff." << escapeMarkup(suite) << "\">\n";
        std::string lines;
        for (const ConditionResult& cr : j.results) lines += conditionLine(cr) + "\n";
        if (failed) {
            std::string first;
            for (const ConditionResult& cr : j.results)
                if (cr.triggered && cr.condition.fail && first.empty()) first = conditionLine(cr);
            x << "      <failure message=\"" << escapeMarkup(first) << "\" type=\"FAIL\">" << escapeMarkup(lines) << "</failure>\n";
        } else if (none) {
            x << "      <skipped message=\"NOT JUDGED: no --fail-on/--warn-on condition\"/>\n";
        }
        x << "      <system-out>" << escapeMarkup(lines + "verdict " + toString(j.verdict) + "\n") << "</system-out>\n";
        x << "    </testcase>\n  </testsuite>\n";
    }
    x << "</testsuites>\n";
    return x.str();
}

} // namespace cmp
