// `shadediff diff` as a CI gate: --fail-on/--warn-on with a comparison scope, the verdict in the
// summary, report.json and the exit status (spot-on-plane: a four-vertex floor under a spot light,
// whose highlight Gouraud cannot carry: its vertices see none of it).
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/image_metadata.h"
#include "gl_test_support.h"
#include "test_support.h"

namespace {

using testutil::q;

const std::string kExe = SHADEDIFF_EXE;

std::string diff(const gltest::TempDir& dir, const std::string& name, const std::string& conditions, int* code) {
    std::string out;
    *code = gltest::runCommand(q(kExe) + " diff " + q(std::string(SHADEDIFF_SCENES) + "/spot-on-plane.json") +
                                        " --width 48 --height 36 --no-ray-phong --out " + q(dir / name) + " " + conditions,
                                    &out);
    return out;
}

std::string lastLine(std::string s) {
    while (!s.empty() && s.back() == '\n') s.pop_back();
    size_t nl = s.rfind('\n');
    return nl == std::string::npos ? s : s.substr(nl + 1);
}

} // namespace

TEST(GlDiffGate, GouraudHighlightLossFailsAndPhongPasses) {
    gltest::TempDir dir("gl_diff_gate");
    int code = -1;
    std::string out = diff(dir, "fail", "--fail-on 'raster-gouraud: specular_loss > 0.5' --junit " + q(dir / "j.xml"), &code);
    EXPECT_EQ(code, 1) << out;
    EXPECT_EQ(lastLine(out).rfind("report: ", 0), 0u) << out;
    EXPECT_NE(out.find("fail-on raster-gouraud-vs-reference: raster-gouraud: specular_loss > 0.5: specular_loss = 1  FAILED"),
              std::string::npos) << out;
    auto j = nlohmann::json::parse(std::ifstream(dir / "fail" / "report.json"));
    EXPECT_EQ(j["verdict"], "FAIL");
    int judged = 0;
    for (const auto& c : j["comparisons"]) {
        if (c["test"] == "raster-gouraud") {
            ++judged;
            EXPECT_EQ(c["verdict"], "FAIL");
            EXPECT_EQ(c["conditions"][0]["triggered"], true);
        } else {
            EXPECT_EQ(c["verdict"], "NOT_JUDGED") << c["test"];
        }
    }
    EXPECT_EQ(judged, 1);
    // Every EXR of the report carries the scene's object names (its one object, a plane).
    for (const char* exr : {"reference.exr", "raster-gouraud.exr"}) {
        std::vector<std::string> names;
        core::readImage(dir / "fail" / exr, {}, names);
        EXPECT_EQ(names, std::vector<std::string>{"plane"}) << exr;
    }
    // JUnit: the three comparisons, one failed, two not judged (skipped). The structure is parsed and
    // checked against the schema by tests/validation/validate_conditions.py.
    std::ifstream xf(dir / "j.xml");
    std::string xml((std::istreambuf_iterator<char>(xf)), std::istreambuf_iterator<char>());
    EXPECT_NE(xml.find("<testsuites name=\"diff\" tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"2\">"),
              std::string::npos) << xml;
    EXPECT_NE(xml.find("<testcase name=\"raster-gouraud-vs-reference\" classname=\"shadediff.diff\">\n      <failure"),
              std::string::npos) << xml;
    // The same condition on phong, which keeps the highlight, passes; a warning does not fail.
    out = diff(dir, "pass", "--fail-on 'raster-phong: specular_loss > 0.5' --warn-on 'raster-gouraud-vs-reference: flip > 0.01'", &code);
    EXPECT_EQ(code, 0) << out;
    EXPECT_NE(out.find("\nWARN\n"), std::string::npos) << out;
    // No condition: nothing judged. A scope naming no comparison: exit 2, nothing written.
    out = diff(dir, "none", "", &code);
    EXPECT_EQ(code, 0) << out;
    EXPECT_NE(out.find("\nNOT JUDGED (no --fail-on/--warn-on condition)\n"), std::string::npos) << out;
    out = diff(dir, "bad", "--fail-on 'raster-gooraud: flip > 0.1'", &code);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find("no comparison is called 'raster-gooraud'"), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad" / "report.json"));
}
