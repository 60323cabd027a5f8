// Per-object comparison: object names from the scene through the EXR metadata, --object's mask, and
// --per-object equal to one --object run per object (library and the real `shadediff compare`).
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cmp/compare.h"
#include "cmp/condition.h"
#include "core/error.h"
#include "core/image.h"
#include "core/image_metadata.h"
#include "core/scene.h"
#include "rt/render.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

using testutil::q;
using testutil::readFile;

// scenes/default.json (a sphere over a floor, both specular) at 64 x 48: the reference traced
// exactly, the test flat-shaded on the meshes; both written as EXR with the scene's object names.
class CmpObject : public ::testing::Test {
  protected:
    static inline fs::path dir, ref, test;
    static void SetUpTestSuite() {
        dir = fs::temp_directory_path() / ("cmp_object_" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
        core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "default.json");
        core::setImageSize(scene, 64, 48);
        rt::RenderOptions o;
        o.progress = false;
        ref = dir / "ref.exr";
        test = dir / "flat.exr";
        core::writeFrame(rt::render(scene, o), ref, std::nullopt, core::objectNames(scene));
        o.shading = core::ShadingMode::Flat;
        core::writeFrame(rt::render(scene, o), test, std::nullopt, core::objectNames(scene));
    }
    static void TearDownTestSuite() { fs::remove_all(dir); }

    int run(const std::string& args, std::string* out) {
        std::string cmd = q(SHADEDIFF_EXE) + " compare " + args + " >" + q(dir / "stdout") + " 2>" + q(dir / "stderr");
        int status = std::system(cmd.c_str());
        *out = readFile(dir / "stdout") + readFile(dir / "stderr");
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
};

std::string errorOf(const std::string& list, const std::vector<std::string>& names) {
    return testutil::usageErrorOf([&] { cmp::parseObjectList(list, names, "ref.exr"); });
}

} // namespace

TEST(CmpObjectNames, FromTheSceneUniqueByIdWhenShared) {
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "default.json");
    EXPECT_EQ(core::objectNames(scene), (std::vector<std::string>{"sphere", "plane"}));
    core::Scene three;
    three.objects.resize(4);
    three.objects[0].shape = core::Shape::Sphere;
    three.objects[1].shape = core::Shape::Plane;
    three.objects[2].shape = core::Shape::Sphere;
    three.objects[3].shape = core::Shape::Mesh;
    three.objects[3].source = "models/bunny.obj";
    EXPECT_EQ(core::objectNames(three), (std::vector<std::string>{"sphere#1", "plane", "sphere#3", "bunny"}));
}

TEST(CmpObjectNames, ParsedAsIdsOrNames) {
    const std::vector<std::string> names = {"sphere", "plane"};
    EXPECT_EQ(cmp::parseObjectList("2", names, "f"), (std::vector<uint32_t>{2}));
    EXPECT_EQ(cmp::parseObjectList("plane, 1,plane", names, "f"), (std::vector<uint32_t>{2, 1}));
    EXPECT_EQ(cmp::parseObjectList("7", {}, "f"), (std::vector<uint32_t>{7})); // no names: any id
    EXPECT_NE(errorOf("floor", names).find("ref.exr: --object 'floor': no object of that name (objects: 1 sphere, 2 plane)"),
              std::string::npos);
    EXPECT_NE(errorOf("3", names).find("ref.exr: --object 3: the scene has 2 objects"), std::string::npos);
    EXPECT_NE(errorOf("1,", names).find("an empty item"), std::string::npos);
    EXPECT_NE(errorOf("0", names).find("from 1 to"), std::string::npos);
    EXPECT_NE(errorOf("sphere", {}).find("it names no objects"), std::string::npos);
}

TEST_F(CmpObject, NamesTravelInTheExrOnly) {
    cmp::ImagePair pair = cmp::readPair(ref, test, {});
    EXPECT_EQ(pair.refObjectNames, (std::vector<std::string>{"sphere", "plane"}));
    core::Frame f;
    f.resize(2, 2, glm::vec3(0));
    core::writeFrame(f, dir / "x.png", std::nullopt, {"a"}); // 8-bit formats carry no metadata
    std::vector<std::string> names = {"stale"};
    core::readImage(dir / "x.png", {}, names);
    EXPECT_TRUE(names.empty());
}

TEST_F(CmpObject, ObjectMaskKeepsOnlyThatObjectsPixels) {
    cmp::ImagePair pair = cmp::readPair(ref, test, {});
    auto ids = cmp::objectIds(pair.ref);
    ASSERT_TRUE(ids);
    size_t n[3] = {0, 0, 0};
    for (uint32_t id : *ids) ++n[std::min<uint32_t>(id, 2)];
    ASSERT_GT(n[1], 0u);
    ASSERT_GT(n[2], 0u);
    cmp::CompareOptions o;
    o.objectNames = pair.refObjectNames;
    cmp::Report all = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    o.objects = {1};
    cmp::Report sphere = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    o.objects = {2};
    cmp::Report plane = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    o.objects = {1, 2};
    cmp::Report both = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    EXPECT_EQ(sphere.metrics.pixels, n[1]);
    EXPECT_EQ(plane.metrics.pixels, n[2]);
    EXPECT_EQ(both.metrics.pixels, n[1] + n[2]);
    EXPECT_EQ(all.metrics.pixels, n[0] + n[1] + n[2]);
    EXPECT_EQ(plane.objectNames, (std::vector<std::string>{"plane"}));
    // The mean absolute error is additive over the pixels: the two objects' sums make both's.
    EXPECT_NEAR(*both.metrics.mae * double(n[1] + n[2]),
                *sphere.metrics.mae * double(n[1]) + *plane.metrics.mae * double(n[2]), 1e-9 * double(n[1] + n[2]));
    // The highlight threshold is relative to each object's own maximum; the floor's specular here is
    // only float noise (far below the sphere's), so it has no highlight at all (see below).
    ASSERT_TRUE(plane.specular && sphere.specular && both.specular);
    EXPECT_LT(plane.specular->refMax, 0.1 * sphere.specular->refMax);
    EXPECT_EQ(both.specular->highlightPixels, sphere.specular->highlightPixels);
}

TEST_F(CmpObject, PerObjectEqualsOneObjectRunPerObject) {
    cmp::ImagePair pair = cmp::readPair(ref, test, {});
    cmp::CompareOptions o;
    o.objectNames = pair.refObjectNames;
    std::vector<cmp::Report> each = cmp::compareEachObject(pair.ref, pair.test, ref.string(), test.string(), o);
    ASSERT_EQ(each.size(), 2u);
    for (uint32_t id = 1; id <= 2; ++id) {
        cmp::CompareOptions one;
        one.objects = {id};
        cmp::Report single = cmp::compareFiles(ref, test, one); // names read from the file here
        EXPECT_EQ(cmp::toJson(each[id - 1]), cmp::toJson(single)) << "object " << id;
        EXPECT_EQ(single.objectNames[0], id == 1 ? "sphere" : "plane");
    }
    o.objects = {2};
    EXPECT_EQ(cmp::compareEachObject(pair.ref, pair.test, "r", "t", o).size(), 1u);
}

TEST_F(CmpObject, CliPerObjectJsonMatchesObjectRunsAndJudgesEachObject) {
    std::string out;
    // Flat shading loses most of the sphere's highlight but little of the floor's, so a specular
    // condition fails the sphere alone.
    ASSERT_EQ(run(q(ref) + " " + q(test) + " --per-object --fail-on 'specular_loss > 0.3' --json " + q(dir / "per.json") +
                      " --junit " + q(dir / "per.xml"),
                  &out),
              1)
        << out;
    EXPECT_NE(out.find("sphere"), std::string::npos) << out;
    EXPECT_NE(out.find("FAIL"), std::string::npos) << out;
    auto per = nlohmann::json::parse(readFile(dir / "per.json"));
    EXPECT_EQ(per["verdict"], "FAIL");
    EXPECT_FALSE(per.contains("conditions")); // the whole image is not judged
    ASSERT_EQ(per["per_object"].size(), 2u);
    std::vector<std::string> verdicts;
    for (uint32_t id = 1; id <= 2; ++id) {
        const auto& entry = per["per_object"][id - 1];
        EXPECT_EQ(entry["objects"][0]["id"], id);
        EXPECT_EQ(entry["objects"][0]["name"], id == 1 ? "sphere" : "plane");
        verdicts.push_back(entry["verdict"]);
        // The same object by name, alone: the same document (the object's entry).
        std::string name = id == 1 ? "sphere" : "plane";
        int code = run(q(ref) + " " + q(test) + " --object " + name + " --fail-on 'specular_loss > 0.3' --json " +
                           q(dir / "one.json"),
                       &out);
        auto one = nlohmann::json::parse(readFile(dir / "one.json"));
        EXPECT_EQ(one, entry) << name;
        EXPECT_EQ(code, one["verdict"] == "FAIL" ? 1 : 0) << out;
    }
    EXPECT_EQ(verdicts, (std::vector<std::string>{"FAIL", "PASS"}));
    // JUnit: one case per object, the sphere's failed.
    std::string xml = readFile(dir / "per.xml");
    EXPECT_NE(xml.find("tests=\"2\" failures=\"1\""), std::string::npos) << xml;
    EXPECT_NE(xml.find("object 1 sphere"), std::string::npos) << xml;
    EXPECT_NE(xml.find("object 2 plane"), std::string::npos) << xml;
}

TEST(CmpObjectNames, ControlCharactersAreEscapedAndDuplicatesRefused) {
    EXPECT_EQ(core::printableName(std::string("a\nb\0c\\", 6)), "a\\x0ab\\x00c\\\\");
    const std::vector<std::string> twice = {"sphere", "sphere"};
    EXPECT_NE(errorOf("sphere", twice).find("several objects have that name (ids 1, 2)"), std::string::npos);
    // An id past the names that the object.id layer shows is an object (as --per-object compares it).
    EXPECT_EQ(cmp::parseObjectList("2", {"sphere"}, "f", {1, 2}), (std::vector<uint32_t>{2}));
    std::vector<std::string> many;
    for (int i = 0; i < 12000; ++i) many.push_back(std::to_string(i).insert(0, 1, 'n'));
    EXPECT_LT(errorOf("nope", many).size(), 400u); // the list of objects is capped
    EXPECT_NE(errorOf("a\nb", {"x"}).find("'a\\x0ab'"), std::string::npos);
}

TEST_F(CmpObject, EmptySelectionFailsEveryConditionAndNoiseIsNoHighlight) {
    cmp::ImagePair pair = cmp::readPair(ref, test, {});
    cmp::CompareOptions o;
    o.objects = {7}; // no pixel of the reference
    cmp::Report none = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    ASSERT_EQ(none.metrics.pixels, 0u);
    ASSERT_TRUE(none.specular);
    EXPECT_TRUE(std::isnan(none.specular->loss));
    std::vector<cmp::Condition> cs = {cmp::parseCondition("specular_loss > 0.5", true, "--fail-on"),
                                      cmp::parseCondition("mae > 0.5", true, "--fail-on")};
    cmp::Judgement j = cmp::judge(none, cs);
    EXPECT_EQ(j.verdict, cmp::Verdict::Fail);
    for (const cmp::ConditionResult& r : j.results) EXPECT_TRUE(std::isnan(r.value)) << r.condition.text;
    // The floor's reference specular at this size is float noise (its highlight is off-screen):
    // below kHighlightFloor x the whole image's maximum it is no highlight, loss 0, said in a note.
    o.objects = {2};
    cmp::Report plane = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    o.objects = {};
    cmp::Report all = cmp::compareImages(pair.ref, pair.test, "r", "t", o);
    ASSERT_TRUE(plane.specular && all.specular);
    ASSERT_LT(plane.specular->refMax, cmp::kHighlightFloor * all.specular->refMax);
    EXPECT_TRUE(plane.specular->noHighlight);
    EXPECT_EQ(plane.specular->loss, 0.0);
    EXPECT_EQ(plane.specular->highlightPixels, 0u);
    bool said = false;
    for (const std::string& n : plane.notes) said |= n.find("no specular highlight") != std::string::npos;
    EXPECT_TRUE(said);
}
