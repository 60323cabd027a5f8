#pragma once
// JUnit XML of judged comparisons (`--junit FILE`): one <testsuite> per comparison holding its metrics
// as properties and one <testcase> with its verdict (FAIL = <failure>, NOT JUDGED = <skipped>).
#include <string>
#include <vector>

#include "cmp/compare.h"
#include "cmp/condition.h"

namespace cmp {

struct JunitCase {
    std::string name;             // the comparison ("ref.exr vs test.exr", "raster-gouraud-vs-reference")
    const Report* report = nullptr;
    const Judgement* judgement = nullptr;
};

// <testsuites name tests failures errors skipped>, per case <testsuite name tests failures errors
// skipped><properties/><testcase name classname>[<failure message>|<skipped/>]<system-out/></testcase>.
std::string junitXml(const std::string& suite, const std::vector<JunitCase>& cases);

} // namespace cmp
