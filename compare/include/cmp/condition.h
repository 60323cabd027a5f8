#pragma once
// Verdict conditions of docs/cli.md (`--fail-on` / `--warn-on 'METRIC OP NUMBER'`): parsed once and
// evaluated over a comparison report, for `compare`, `diff` and every other caller.
#include <optional>
#include <string>
#include <vector>

#include "cmp/compare.h"

namespace cmp {

enum class ConditionOp { Greater, GreaterEqual, Less, LessEqual };

struct Condition {
    std::string text;        // as written (trimmed)
    std::string scope;       // "NAME: EXPR" in diff: the comparisons it judges ("" = every one)
    std::string metric;      // a report key: "mae", "specular_loss", "p99", "over", ...
    double argument = 0;     // T of over(T)
    ConditionOp op = ConditionOp::Greater;
    double limit = 0;
    bool fail = true;        // --fail-on (true) or --warn-on
    std::string name() const; // the metric as written back: "over(0.05)", "p99", "mae"
};

// Parses "[SCOPE:] METRIC OP NUMBER" (spaces optional; OP one of > >= < <=; NUMBER finite; SCOPE a
// comparison name, checked by the caller). `option` names the command-line option in the message: a
// bad expression throws core::Error (exit 2) naming it and the text.
Condition parseCondition(const std::string& text, bool fail, const std::string& option);
// The metric keys a condition may name (over(T) written as "over(T)"), for messages and docs.
const std::vector<std::string>& conditionMetrics();
// The old `--metric M --fail X / --warn X` as a condition: worse than X (lower for psnr and ssim).
Condition thresholdCondition(Metric metric, double limit, bool fail);

// The value a condition reads from a report: nullopt when the report does not hold that quantity
// (specular_loss without specular layers, hdr_flip not computed, ...). NaN when it cannot be trusted.
std::optional<double> conditionValue(const Report& report, const Condition& condition);

// The conditions of a single comparison (`compare` without --batch): a 'NAME:' scope, which picks
// among many, and hdr_flip with HDR-FLIP off are refused (exit 2). `failName`/`warnName` and `hdrOff`
// say how the front end spells the options ("--fail-on", "--hdr off").
void checkSingleComparisonConditions(const std::vector<Condition>& conditions, CompareOptions::Hdr hdr,
                                     const std::string& failName, const std::string& warnName,
                                     const std::string& hdrOff);

struct ConditionResult {
    Condition condition;
    double value = 0;        // NaN when untrustworthy
    bool triggered = false;  // the expression holds, or the value is NaN
};

struct Judgement {
    Verdict verdict = Verdict::None; // None when no condition was given
    std::vector<ConditionResult> results;
};

// Every condition evaluated: FAIL when a fail condition holds, else WARN when a warn condition holds,
// else PASS; None without conditions. A condition naming a quantity the report lacks throws
// core::Error (exit 2) naming the condition and `context` (the comparison).
Judgement judge(const Report& report, const std::vector<Condition>& conditions, const std::string& context = "");

} // namespace cmp
