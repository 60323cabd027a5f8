// The scene loader: defaults, light and material rules, transforms baked with the inverse
// transpose, and the exact messages for bad input ("FILE: /json/path: what").
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/image.h"
#include "core/limits.h"
#include "core/scene.h"
#include "core/shapes.h"
#include "core/texture.h"

namespace {

namespace fs = std::filesystem;

// Scenes in memory resolve relative paths against the test data folder.
const fs::path kData = fs::path(SHADEDIFF_TEST_DATA);

core::Scene fromText(const std::string& text) { return core::loadSceneFromText(text, "test.json", kData); }

std::string errorOf(const std::string& text) {
    try {
        fromText(text);
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        std::string msg = e.what();
        EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
        return msg;
    }
    ADD_FAILURE() << "accepted: " << text;
    return "";
}

const char* kMinimal = R"({ "objects": [ { "shape": "sphere" } ] })";

TEST(SceneDefaults, ImageCameraMaterialsAndObjects) {
    core::Scene s = fromText(kMinimal);
    EXPECT_EQ(s.width, 800);
    EXPECT_EQ(s.height, 600);
    EXPECT_EQ(s.background, glm::vec3(0));
    EXPECT_EQ(s.camera.eye, glm::vec3(0, 0, 5));
    EXPECT_EQ(s.camera.fovy, 45.0f);
    EXPECT_EQ(s.specularModel, core::SpecularModel::Phong);
    EXPECT_TRUE(s.twoSided);
    ASSERT_EQ(s.objects.size(), 1u);
    const core::Object& o = s.objects[0];
    EXPECT_EQ(o.shape, core::Shape::Sphere);
    EXPECT_EQ(o.mesh.triangleCount(), core::sphereTriangles(64, 32)); // default tessellation
    ASSERT_TRUE(o.sphere.has_value());
    EXPECT_EQ(o.sphere->radius, 1.0f);
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].name, "(default)");
    EXPECT_EQ(o.material, 0);
    EXPECT_EQ(s.materials[0].diffuse, glm::vec3(0.8f));
    EXPECT_EQ(s.materials[0].ambient, glm::vec3(0.8f));
    EXPECT_EQ(s.triangleCount(), o.mesh.triangleCount());
    core::Bounds b = s.worldBounds();
    EXPECT_NEAR(b.hi.y, 1.0f, 1e-6f);
    EXPECT_NEAR(b.lo.y, -1.0f, 1e-6f);
}

TEST(SceneDefaults, MaterialAmbientFollowsDiffuseAndExplicitValuesStay) {
    core::Scene s = fromText(R"({
      // comments are allowed
      "materials": {
        "a": { "diffuse": [0.2, 0.4, 0.6] },
        "b": { "diffuse": [1, 0, 0], "ambient": [0.1, 0.1, 0.1], "specular": [1, 1, 1],
               "shininess": 0, "emission": [0, 0, 2] }
      },
      /* block comment */
      "objects": [ { "shape": "cube", "material": "b" }, { "shape": "plane", "material": "a" } ]
    })");
    ASSERT_EQ(s.materials.size(), 2u); // in the file's order, no default needed
    EXPECT_EQ(s.materials[0].name, "a");
    EXPECT_EQ(s.materials[0].ambient, glm::vec3(0.2f, 0.4f, 0.6f));
    EXPECT_EQ(s.materials[0].specular, glm::vec3(0));
    EXPECT_EQ(s.materials[0].shininess, 32.0f);
    EXPECT_EQ(s.materials[1].ambient, glm::vec3(0.1f));
    EXPECT_EQ(s.materials[1].shininess, 0.0f);
    EXPECT_EQ(s.materials[1].emission, glm::vec3(0, 0, 2));
    EXPECT_EQ(s.objects[0].material, 1);
    EXPECT_EQ(s.objects[0].mesh.materials, std::vector<uint32_t>(12, 1));
    EXPECT_EQ(s.objects[1].material, 0);
}

TEST(SceneLights, ColorIntensityAttenuationAndCones) {
    core::Scene s = fromText(R"({
      "lights": [
        { "type": "ambient", "color": [0.1, 0.2, 0.3], "intensity": 2 },
        { "type": "point", "position": [1, 2, 3], "color": [1, 0.5, 0.25], "intensity": 4,
          "attenuation": [1, 0.09, 0.032] },
        { "type": "spot", "position": [0, 4, 0], "direction": [0, -2, 0], "inner_angle": 60,
          "outer_angle": 90, "exponent": 2, "diffuse": [1, 1, 1], "specular": [0.5, 0.5, 0.5] },
        { "type": "distant", "direction": [0, 0, -3] }
      ],
      "objects": []
    })");
    ASSERT_EQ(s.lights.size(), 4u);
    EXPECT_EQ(s.lights[0].type, core::LightType::Ambient);
    EXPECT_NEAR(glm::length(s.lights[0].color - glm::vec3(0.2f, 0.4f, 0.6f)), 0.0f, 1e-7f);
    EXPECT_EQ(s.lights[1].diffuse, glm::vec3(4, 2, 1)); // color stands for diffuse and specular
    EXPECT_EQ(s.lights[1].specular, glm::vec3(4, 2, 1));
    EXPECT_EQ(s.lights[1].attenuation, glm::vec3(1, 0.09f, 0.032f));
    EXPECT_EQ(s.lights[2].direction, glm::vec3(0, -1, 0)); // normalized by finalizeLight
    EXPECT_NEAR(s.lights[2].cosInner, 0.5f, 1e-6f);
    EXPECT_NEAR(s.lights[2].cosOuter, 0.0f, 1e-6f);
    EXPECT_EQ(s.lights[2].specular, glm::vec3(0.5f));
    EXPECT_EQ(s.lights[2].exponent, 2.0f);
    EXPECT_EQ(s.lights[3].direction, glm::vec3(0, 0, -1));
    EXPECT_EQ(s.lights[3].diffuse, glm::vec3(1)); // defaults: white, intensity 1
}

TEST(SceneTransforms, NormalsUseTheInverseTransposeOfANonUniformScale) {
    core::Scene s = fromText(R"({ "objects": [ { "shape": "sphere", "segments": 16, "rings": 8,
        "transform": { "scale": [2, 1, 1] } } ] })");
    const core::Mesh& m = s.objects[0].mesh;
    // The ellipsoid x^2/4 + y^2 + z^2 = 1 has the normal along its gradient (x/4, y, z).
    for (size_t i = 0; i < m.vertexCount(); ++i) {
        glm::vec3 p = m.positions[i];
        EXPECT_NEAR(p.x * p.x / 4 + p.y * p.y + p.z * p.z, 1.0f, 1e-5f);
        glm::vec3 expected = glm::normalize(glm::vec3(p.x / 4, p.y, p.z));
        EXPECT_NEAR(glm::length(m.normals[i] - expected), 0.0f, 1e-5f) << "vertex " << i;
    }
    ASSERT_TRUE(s.objects[0].sphere.has_value());
    EXPECT_EQ(s.objects[0].sphere->worldFromObject[0][0], 2.0f);
}

TEST(SceneTransforms, TranslateRotateScaleOrderAndRowMajorMatrix) {
    // T * R * S: scale 2, then 90 degrees about +y (x -> -z), then move by (1, 0, 0).
    core::Scene s = fromText(R"({ "objects": [
      { "shape": "quad", "transform": { "scale": 2, "rotate": [[90, 0, 1, 0]], "translate": [1, 0, 0] } },
      { "shape": "quad", "transform": { "matrix": [1, 0, 0, 5,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1] } },
      { "shape": "quad", "transform": { "rotate": [[90, 0, 0, 1], [90, 0, 1, 0]] } }
    ] })");
    const core::Mesh& a = s.objects[0].mesh;
    EXPECT_NEAR(glm::length(a.positions[1] - glm::vec3(1, 1, -1)), 0.0f, 1e-6f); // from (0.5, 0.5, 0)
    EXPECT_NEAR(glm::length(a.normals[0] - glm::vec3(1, 0, 0)), 0.0f, 1e-6f);     // +z turned to +x
    const core::Mesh& b = s.objects[1].mesh;
    EXPECT_EQ(b.positions[1], glm::vec3(5.5f, 0.5f, 0));                         // row-major: x += 5
    // Rotations apply in order: (1, 0, 0) -> z by 90 -> (0, 1, 0) -> y by 90 -> (0, 1, 0);
    // the front normal (0, 0, 1) -> (0, 0, 1) -> (1, 0, 0).
    EXPECT_NEAR(glm::length(s.objects[2].mesh.normals[0] - glm::vec3(1, 0, 0)), 0.0f, 1e-6f);
}

TEST(SceneTransforms, AMirrorKeepsTrianglesCounterClockwiseFromOutside) {
    core::Scene s = fromText(R"({ "objects": [ { "shape": "cube", "transform": { "scale": [-1, 1, 1] } } ] })");
    const core::Mesh& m = s.objects[0].mesh;
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        glm::vec3 c = (m.positions[m.triangles[t].x] + m.positions[m.triangles[t].y] + m.positions[m.triangles[t].z]) / 3.0f;
        EXPECT_GT(glm::dot(m.faceNormals[t], c), 0.0f);
        EXPECT_GT(glm::dot(m.normals[m.triangles[t].x], m.faceNormals[t]), 0.0f);
    }
}

TEST(SceneTextures, CheckerAndFileTexturesWithSamplerSettings) {
    core::Scene s = fromText(R"({
      "materials": {
        "c": { "texture": { "checker": { "squares": [2, 2], "colors": [[1, 1, 1], [0, 0, 0]],
                                         "resolution": [4, 4] }, "mag_filter": "nearest",
                            "wrap_s": "clamp_to_border", "border_color": [1, 0, 0, 1] } },
        "f": { "texture": { "file": "obj/two_by_two.png", "wrap_t": "mirrored_repeat",
                            "colorspace": "linear", "min_filter": "nearest" } }
      },
      "objects": [ { "shape": "plane", "material": "c" }, { "shape": "plane", "material": "f" } ]
    })");
    ASSERT_EQ(s.textures.size(), 2u);
    const core::Texture& c = s.textures[size_t(s.materials[0].texture)];
    EXPECT_EQ(c.width, 4);
    EXPECT_EQ(c.magFilter, core::Filter::Nearest);
    EXPECT_EQ(c.wrapS, core::Wrap::ClampToBorder);
    EXPECT_EQ(c.borderColor, glm::vec4(1, 0, 0, 1));
    const core::Texture& f = s.textures[size_t(s.materials[1].texture)];
    EXPECT_EQ(f.name, "obj/two_by_two.png");
    EXPECT_EQ(f.width, 2);
    EXPECT_EQ(f.wrapT, core::Wrap::MirroredRepeat);
    EXPECT_EQ(f.minFilter, core::Filter::Nearest);
    EXPECT_EQ(f.magFilter, core::Filter::Linear);
}

TEST(SceneMeshes, ObjWithOverrideAndWithItsMtl) {
    core::Scene s = fromText(R"({ "materials": { "m": {} }, "objects": [
      { "shape": "mesh", "file": "obj/usemtl.obj" },
      { "shape": "mesh", "file": "obj/missing_mtl.obj", "material": "m", "normals": "flat" } ] })");
    ASSERT_EQ(s.objects.size(), 2u);
    EXPECT_EQ(s.objects[0].source, "obj/usemtl.obj");
    EXPECT_EQ(s.objects[0].material, -1); // two MTL materials
    EXPECT_EQ(s.objects[1].material, 0);
    EXPECT_EQ(s.materials.size(), 3u);    // m, usemtl.obj:red, usemtl.obj:textured
}

// A SceneFileCache (bench's: every job's scene is loaded twice) reads each texture and OBJ file
// once, and the scenes it gives are those of an uncached load.
TEST(SceneMeshes, AFileCacheReadsEachFileOnceAndLoadsTheSameScene) {
    const std::string text = R"({ "materials": { "f": { "texture": { "file": "obj/two_by_two.png" } } },
      "objects": [ { "shape": "mesh", "file": "obj/usemtl.obj" }, { "shape": "plane", "material": "f" } ] })";
    const core::Scene plain = fromText(text);
    core::SceneFileCache cache;
    for (int round = 0; round < 3; ++round) {
        const core::Scene s = core::loadSceneFromText(text, "test.json", kData, &cache);
        EXPECT_EQ(cache.reads(), 2u) << "the OBJ (with its MTL and map_Kd) and the texture file, once";
        ASSERT_EQ(s.textures.size(), plain.textures.size());
        for (size_t t = 0; t < s.textures.size(); ++t) {
            EXPECT_EQ(s.textures[t].name, plain.textures[t].name);
            EXPECT_EQ(s.textures[t].width, plain.textures[t].width);
        }
        ASSERT_EQ(s.objects.size(), plain.objects.size());
        EXPECT_EQ(s.objects[0].mesh.triangles, plain.objects[0].mesh.triangles);
        EXPECT_EQ(s.objects[0].mesh.materials, plain.objects[0].mesh.materials);
        EXPECT_EQ(s.materials.size(), plain.materials.size());
        EXPECT_EQ(s.inputs, plain.inputs);
    }
    // Another colour space is another decode of the same file.
    core::loadSceneFromText(R"({ "materials": { "f": { "texture": { "file": "obj/two_by_two.png", "colorspace": "linear" } } },
      "objects": [ { "shape": "plane", "material": "f" } ] })", "test.json", kData, &cache);
    EXPECT_EQ(cache.reads(), 3u);
}

struct BadCase {
    const char* name;
    std::string text;
    std::string expected; // the whole message, or the parts that must appear
    bool exact;
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class SceneErrors : public testing::TestWithParam<BadCase> {};

TEST_P(SceneErrors, MessageNamesFilePathAndProblem) {
    const BadCase& c = GetParam();
    std::string msg = errorOf(c.text);
    if (c.exact) {
        EXPECT_EQ(msg, c.expected);
    } else {
        EXPECT_EQ(msg.rfind("test.json", 0), 0u) << msg;
        std::string rest = c.expected;
        size_t start = 0;
        while (start <= rest.size()) { // '|'-separated parts
            size_t bar = rest.find('|', start);
            std::string part = rest.substr(start, bar == std::string::npos ? std::string::npos : bar - start);
            EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
            if (bar == std::string::npos) break;
            start = bar + 1;
        }
    }
}

std::string objects(const std::string& obj) { return R"({ "objects": [ )" + obj + " ] }"; }
std::string light(const std::string& l) { return R"({ "lights": [ )" + l + R"( ], "objects": [] })"; }
std::string camera(const std::string& c) { return R"({ "camera": { )" + c + R"( }, "objects": [] })"; }

const BadCase kBad[] = {
    {"UnknownKeyWithSuggestion",
     R"({ "materials": { "red": { "diffuse": [1, 0, 0], "shinyness": 8 } }, "objects": [] })",
     "test.json: /materials/red/shinyness: unknown key 'shinyness'; did you mean 'shininess'?", true},
    {"UnknownTopLevelKey", R"({ "object": [] })", "test.json: /object: unknown key 'object'; did you mean 'objects'?", true},
    {"WrongType", camera(R"("fovy": "45")"), "test.json: /camera/fovy: expected a number, got a string", true},
    {"FovyOutOfRange", camera(R"("fovy": 180)"), "/camera/fovy|out of range|[0.01, 180)", false},
    {"NearNotPositive", camera(R"("near": 0)"), "/camera/near|must be > 0", false},
    {"FarBeforeNear", camera(R"("near": 2, "far": 1)"), "/camera/far|0 < near < far", false},
    {"EyeEqualsTarget", camera(R"("eye": [1, 2, 3], "target": [1, 2, 3])"), "/camera/target|eye and target must differ", false},
    {"UpParallel", camera(R"("eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 1, 0])"), "/camera/up|parallel", false},
    {"WidthZero", R"({ "image": { "width": 0 }, "objects": [] })", "/image/width|out of range|1 .. 16384", false},
    {"HeightOverLimit", R"({ "image": { "height": 20000 }, "objects": [] })", "/image/height|1 .. 16384", false},
    {"WidthNotInteger", R"({ "image": { "width": 640.5 }, "objects": [] })", "/image/width|expected an integer", false},
    {"AttenuationAllZero", light(R"({ "type": "point", "position": [0, 1, 0], "attenuation": [0, 0, 0] })"),
     "/lights/0/attenuation|not all be 0", false},
    {"AttenuationNegative", light(R"({ "type": "point", "position": [0, 1, 0], "attenuation": [1, -1, 0] })"),
     "/lights/0/attenuation/1|>= 0", false},
    {"ZeroDirection", light(R"({ "type": "distant", "direction": [0, 0, 0] })"), "/lights/0/direction|must not be zero", false},
    {"NegativeColour", light(R"({ "type": "ambient", "color": [0.1, -0.1, 0] })"), "/lights/0/color/1|>= 0", false},
    {"UnknownLightType", light(R"({ "type": "spt" })"), "/lights/0/type|unknown value 'spt'|did you mean 'spot'?", false},
    {"SpotInnerOverOuter",
     light(R"({ "type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "inner_angle": 30, "outer_angle": 20 })"),
     "/lights/0/outer_angle|0 <= inner_angle <= outer_angle <= 90", false},
    {"SpotOuterOver90",
     light(R"({ "type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "inner_angle": 30, "outer_angle": 95 })"),
     "/lights/0/outer_angle|<= 90", false},
    {"PointWithoutPosition", light(R"({ "type": "point" })"), "/lights/0|missing key 'position'", false},
    {"ColorAndDiffuse", light(R"({ "type": "distant", "direction": [0, -1, 0], "color": [1, 1, 1], "diffuse": [1, 1, 1] })"),
     "/lights/0/diffuse|either 'color' or 'diffuse'", false},
    {"KeyOfAnotherLightType", light(R"({ "type": "ambient", "color": [1, 1, 1], "position": [0, 0, 0] })"),
     "/lights/0/position|unknown key 'position'", false},
    {"NegativeShininess", R"({ "materials": { "m": { "shininess": -1 } }, "objects": [] })",
     "/materials/m/shininess|must be >= 0", false},
    {"DanglingMaterial",
     R"({ "materials": { "red_plastic": {} }, "objects": [ { "shape": "cube", "material": "red_plastc" } ] })",
     "test.json: /objects/0/material: no material named 'red_plastc'; did you mean 'red_plastic'?", true},
    {"TessellationTooLow", objects(R"({ "shape": "sphere", "segments": 2 })"), "/objects/0/segments|3 .. 65536", false},
    {"TessellationTooHigh", objects(R"({ "shape": "torus", "rings": 70000 })"), "/objects/0/rings|3 .. 65536", false},
    {"OverTheTriangleLimit", objects(R"({ "shape": "sphere", "segments": 65536, "rings": 65536 })"),
     "/objects/0|8589803520 triangles|limit", false},
    // Under the triangle limit (715827882), over the memory of any machine below 168 GB.
    {"OverTheMemory", objects(R"({ "shape": "sphere", "segments": 65536, "rings": 5000 })"),
     "/objects/0|655228928 triangles|memory available", false},
    {"ZeroScale", objects(R"({ "shape": "cube", "transform": { "scale": [1, 0, 1] } })"),
     "/objects/0/transform/scale|must not be zero", false},
    {"SingularMatrix",
     objects(R"({ "shape": "cube", "transform": { "matrix": [1, 0, 0, 0,  1, 0, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1] } })"),
     "/objects/0/transform/matrix|singular", false},
    {"ZeroRotationAxis", objects(R"({ "shape": "cube", "transform": { "rotate": [[30, 0, 0, 0]] } })"),
     "/objects/0/transform/rotate/0|axis must not be zero", false},
    {"RotateNotAList", objects(R"({ "shape": "cube", "transform": { "rotate": [30, 0, 1, 0] } })"),
     "/objects/0/transform/rotate|[[angle, ax, ay, az]]", false},
    {"UnknownShape", objects(R"({ "shape": "sphre" })"), "/objects/0/shape|unknown value 'sphre'|did you mean 'sphere'?", false},
    {"ShapeKeyOnWrongShape", objects(R"({ "shape": "cube", "radius": 1 })"), "/objects/0/radius|unknown key 'radius'", false},
    {"MissingTexture",
     R"({ "materials": { "m": { "texture": { "file": "nothere.png" } } }, "objects": [] })",
     "/materials/m/texture/file|file not found: 'nothere.png'", false},
    {"MissingObj", objects(R"({ "shape": "mesh", "file": "nothere.obj" })"), "/objects/0/file|file not found: 'nothere.obj'", false},
    {"BadObjInside", objects(R"({ "shape": "mesh", "file": "obj/index0.obj" })"),
     "test.json: /objects/0/file: |index0.obj:4: |index 0", false},
    {"BadWrapWithSuggestion",
     R"({ "materials": { "m": { "texture": { "checker": {}, "wrap_s": "clamp" } } }, "objects": [] })",
     "/materials/m/texture/wrap_s|unknown value 'clamp'|allowed: repeat, mirrored_repeat", false},
    {"FloatOverflow", objects(R"({ "shape": "sphere", "radius": 1e39 })"), "/objects/0/radius|32-bit float", false},
    {"InfiniteNumber", objects(R"({ "shape": "sphere", "radius": 1e999 })"),
     "test.json: /objects/0/radius: invalid JSON: number overflow parsing '1e999' (numbers must be finite)", true},
    {"DuplicateKey", R"({ "objects": [ { "shape": "cube", "size": 1, "size": 2 } ] })", "/objects/0/size|duplicate key 'size'", false},
    {"JsonSyntaxError", "{\n  \"objects\": [\n    { \"shape\": \"cube\", }\n  ]\n}", "test.json:3:|invalid JSON", false},
    {"NotAnObject", R"([1, 2])", "test.json: /: expected an object, got an array", true},
    {"DegenerateQuad", objects(R"({ "shape": "quad", "positions": [[0, 0, 0], [0, 0, 0], [0, 0, 0], [1, 0, 0]] })"),
     "/objects/0/positions|degenerate", false},
    {"TorusMinorOverMajor", objects(R"({ "shape": "torus", "major_radius": 1, "minor_radius": 2 })"),
     "/objects/0/minor_radius|minor_radius < major_radius", false},
};

INSTANTIATE_TEST_SUITE_P(Bad, SceneErrors, testing::ValuesIn(kBad),
                         [](const testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

TEST(SceneFiles, MissingSceneFileIsAnError) {
    try {
        core::loadScene(kData / "scenes" / "nothere.json");
        FAIL() << "accepted";
    } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find("nothere.json: scene file not found"), std::string::npos) << e.what();
    }
}

TEST(SceneFiles, EveryShippedSceneLoadsWithTrianglesLightsAndACamera) {
    const fs::path dir = SHADEDIFF_SCENES;
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (e.path().extension() != ".json") continue;
        ++n;
        SCOPED_TRACE(e.path().string());
        core::Scene s = core::loadScene(e.path());
        EXPECT_GT(s.triangleCount(), 0u);
        EXPECT_FALSE(s.lights.empty());
        EXPECT_LE(s.width, 800); // moderate sizes keep CI fast
        EXPECT_LE(s.height, 600);
        // A leading comment says what the scene demonstrates.
        std::ifstream in(e.path());
        std::string first;
        std::getline(in, first);
        EXPECT_EQ(first.rfind("//", 0), 0u) << "first line: " << first;
        for (const core::Object& o : s.objects) {
            ASSERT_EQ(o.mesh.uvs.size(), o.mesh.vertexCount());
            ASSERT_EQ(o.mesh.materials.size(), o.mesh.triangleCount());
        }
    }
    EXPECT_GE(n, 10u); // the ten scenes of the issue
}

TEST(NearestKey, EditDistanceSuggestions) {
    std::vector<std::string> keys = {"shininess", "specular", "diffuse", "ambient"};
    EXPECT_EQ(core::nearestKey("shinyness", keys), "shininess");
    EXPECT_EQ(core::nearestKey("Diffuse", keys), "diffuse");
    EXPECT_EQ(core::nearestKey("specullar", keys), "specular");
    EXPECT_EQ(core::nearestKey("zzz", keys), "");
    EXPECT_EQ(core::nearestKey("x", {}), "");
}

TEST(SetImageSize, ChecksTheLimits) {
    core::Scene s;
    core::setImageSize(s, 16384, 1);
    EXPECT_EQ(s.width, 16384);
    EXPECT_THROW(core::setImageSize(s, 0, 10), core::Error);
    EXPECT_THROW(core::setImageSize(s, 10, 16385), core::Error);
}

// ---- issue 12: the limits at their edges (the value at the limit loads, the next one is refused)
// and bounded work.

std::string sceneWith(const std::string& camera, const std::string& objects = R"([ { "shape": "sphere" } ])") {
    return R"({ "camera": )" + camera + R"(, "objects": )" + objects + " }";
}

TEST(SceneNumberLimits, EachLimitHoldsAtItsEdge) {
    // kMaxCoordinate: an eye at 1e12 is a scene, one float step beyond it is not.
    core::Scene s = fromText(sceneWith(R"({ "eye": [0, 0, 1e12], "far": 1e13 })"));
    EXPECT_EQ(s.camera.eye.z, 1e12f);
    EXPECT_NE(errorOf(sceneWith(R"({ "eye": [0, 0, 1.0001e12] })")).find("/camera/eye/2"), std::string::npos);
    // kMinFovy and kMaxFar.
    EXPECT_NO_THROW(fromText(sceneWith(R"({ "fovy": 0.01 })")));
    EXPECT_NE(errorOf(sceneWith(R"({ "fovy": 0.0099 })")).find("/camera/fovy"), std::string::npos);
    EXPECT_NE(errorOf(sceneWith(R"({ "far": 1.01e13 })")).find("/camera/far"), std::string::npos);
    // kMinLength on a radius and on a scale; the world check on their product.
    EXPECT_NO_THROW(fromText(sceneWith("{}", R"([ { "shape": "sphere", "radius": 1e-9 } ])")));
    EXPECT_NE(errorOf(sceneWith("{}", R"([ { "shape": "sphere", "radius": 9e-10 } ])")).find("/objects/0/radius"),
              std::string::npos);
    EXPECT_NE(errorOf(sceneWith("{}", R"([ { "shape": "cube", "transform": { "scale": [1, 1e-10, 1] } } ])"))
                  .find("/objects/0/transform/scale"),
              std::string::npos);
    EXPECT_NO_THROW(fromText(sceneWith("{}", R"([ { "shape": "sphere", "radius": 1e6, "transform": { "scale": 1e6 } } ])")));
    EXPECT_NE(errorOf(sceneWith("{}", R"([ { "shape": "sphere", "radius": 1e6, "transform": { "scale": 2e6 } } ])"))
                  .find("/objects/0/transform: the object reaches"),
              std::string::npos);
    // Colours and exponents.
    EXPECT_NO_THROW(fromText(R"({ "materials": { "m": { "diffuse": [1e6, 0, 0], "shininess": 1e6 } } })"));
    EXPECT_NE(errorOf(R"({ "materials": { "m": { "diffuse": [1.01e6, 0, 0] } } })").find("/materials/m/diffuse/0"),
              std::string::npos);
    EXPECT_NE(errorOf(R"({ "materials": { "m": { "shininess": 1.01e6 } } })").find("/materials/m/shininess"),
              std::string::npos);
    // Attenuation: 0 is allowed (the usual [1, 0, 0]), tiny non-zero factors are not.
    EXPECT_NO_THROW(fromText(R"({ "lights": [ { "type": "point", "position": [0, 1, 0], "attenuation": [0, 0, 1e-6] } ] })"));
    EXPECT_NE(errorOf(R"({ "lights": [ { "type": "point", "position": [0, 1, 0], "attenuation": [0, 0, 1e-7] } ] })")
                  .find("/lights/0/attenuation/2"),
              std::string::npos);
}

TEST(SceneNumberLimits, AnObjMeshBeyondTheWorldIsRefusedAfterItsTransform) {
    // The OBJ's own numbers are finite floats; only its world-space extent is out of range.
    fs::path dir = fs::temp_directory_path() / ("scene-limit-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "far.obj") << "v 0 0 0\nv 1e11 0 0\nv 0 1 0\nf 1 2 3\n";
    const std::string mesh = R"({ "objects": [ { "shape": "mesh", "file": "far.obj", "transform": { "scale": )";
    EXPECT_NO_THROW(core::loadSceneFromText(mesh + "1 } } ] }", "test.json", dir));
    try {
        core::loadSceneFromText(mesh + "100 } } ] }", "test.json", dir);
        ADD_FAILURE() << "accepted";
    } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find("/objects/0/transform: the object reaches 9.99"), std::string::npos)
            << e.what();
    }
    fs::remove_all(dir);
}

TEST(SceneJson, NestingIsBoundedAtTheLimit) {
    // kMaxJsonDepth = 64 levels: the document itself is level 1.
    auto nested = [](int levels) {
        return R"({ "objects": )" + std::string(size_t(levels - 1), '[') + std::string(size_t(levels - 1), ']') + " }";
    };
    std::string at = errorOf(nested(core::kMaxJsonDepth)); // loads as JSON, then fails as a scene
    EXPECT_EQ(at.find("nested deeper"), std::string::npos) << at;
    std::string over = errorOf(nested(core::kMaxJsonDepth + 1));
    EXPECT_NE(over.find("nested deeper than 64"), std::string::npos) << over;
    std::string deep = errorOf(nested(100000)); // 200 KB: refused at level 65, no 10 GB of pointers
    EXPECT_NE(deep.find("nested deeper than 64"), std::string::npos);
}

TEST(NearestKey, WorkIsBoundedAndTheAnswerStable) {
    // 200 names of 5,000 characters: no suggestion for such a word, and no work on such names.
    std::vector<std::string> longNames;
    for (int i = 0; i < 200; ++i) longNames.push_back(std::string(5000, char('a' + i % 26)) + std::to_string(i));
    EXPECT_EQ(core::nearestKey(longNames[7] + "x", longNames), "");
    EXPECT_EQ(core::nearestKey("shinyness", longNames), "");
    // Many short names: the right one is still found, and the same one every time.
    std::vector<std::string> many;
    for (int i = 0; i < 20000; ++i) many.push_back("material_" + std::to_string(i));
    many.push_back("red_plastic");
    std::string first = core::nearestKey("red_plastc", many);
    EXPECT_EQ(first, "red_plastic");
    EXPECT_EQ(core::nearestKey("red_plastc", many), first);
    // The messages that list names stay one short line.
    std::string text = R"({ "materials": {)";
    for (int i = 0; i < 100; ++i) text += std::string(i ? "," : "") + "\"mat" + std::to_string(i) + "\": {}";
    text += R"(}, "objects": [ { "shape": "sphere", "material": "zzzzzzzzzzzzzzzzzzzzzz" } ] })";
    std::string msg = errorOf(text);
    EXPECT_NE(msg.find("(80 more)"), std::string::npos) << msg;
    EXPECT_LT(msg.size(), 400u);
}

} // namespace

// core/limits.h: the one check of each render setting, with the message every caller prints.
namespace {

std::string limitError(const std::function<void()>& check) {
    try {
        check();
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        return e.what();
    }
    return "";
}

} // namespace

TEST(Limits, SppIsAPerfectSquareUpTo1024) {
    for (long long ok : {1, 4, 9, 16, 961, 1024}) EXPECT_EQ(limitError([&] { core::checkSpp(ok); }), "") << ok;
    for (long long bad : {0LL, -4LL, 2LL, 3LL, 1023LL, 1025LL, 1089LL, 1LL << 40}) {
        const std::string e = limitError([&] { core::checkSpp(bad, "--spp"); });
        EXPECT_EQ(e, "--spp " + std::to_string(bad) + ": must be a perfect square from 1 to 1024 (1, 4, 9, ...)");
    }
    // The caller's spelling first (Python's keyword), the same words after it.
    EXPECT_EQ(limitError([] { core::checkSpp(2, "spp"); }), "spp 2: must be a perfect square from 1 to 1024 (1, 4, 9, ...)");
}

TEST(Limits, ImageSizeMsaaAndAovNames) {
    EXPECT_EQ(limitError([] { core::checkImageSize(1, core::kMaxImageSize); }), "");
    EXPECT_EQ(limitError([] { core::checkImageSize(0, 5); }), "image size 0x5: width and height must be from 1 to 16384");
    EXPECT_NE(limitError([] { core::checkImageSize(5, core::kMaxImageSize + 1); }), "");
    EXPECT_EQ(limitError([] { core::checkImageSide(16385, "--width"); }), "--width 16385: must be from 1 to 16384");
    EXPECT_EQ(limitError([] { core::checkImageSide(1, "--width"); }), "");
    // setImageSize (the CLI's --width/--height on a loaded scene) applies the same rule.
    core::Scene s;
    EXPECT_EQ(limitError([&] { core::setImageSize(s, -1, 4); }), "image size -1x4: width and height must be from 1 to 16384");
    for (long long ok : {1, 4, 64}) EXPECT_EQ(limitError([&] { core::checkMsaa(ok); }), "");
    for (long long bad : {0, -1, 65})
        EXPECT_EQ(limitError([&] { core::checkMsaa(bad, "--msaa"); }), "--msaa " + std::to_string(bad) + ": must be from 1 to 64");
    EXPECT_EQ(limitError([] { core::checkMsaa(0, "msaa"); }), "msaa 0: must be from 1 to 64");
    for (long long ok : {0, 1, 1000}) EXPECT_EQ(limitError([&] { core::checkThreads(ok, "--threads"); }), "");
    EXPECT_EQ(limitError([] { core::checkThreads(-1, "threads"); }), "threads -1: must be >= 0 (0: all hardware threads)");
    for (const std::string& n : core::aovNames()) EXPECT_EQ(limitError([&] { core::checkAovName(n, "--aov"); }), "") << n;
    EXPECT_EQ(limitError([] { core::checkAovName("bogus", "--aov"); }),
              "--aov 'bogus': unknown layer (allowed: color, ambient, diffuse, specular, emission, normal, depth, object, uv)");
}

// core/enum_names.h: one table per enum; every value has one name there and the loader reads it.
TEST(EnumNames, EveryValueHasOneNameAndTheLoaderReadsIt) {
    for (const auto& e : core::kWrapNames) {
        EXPECT_EQ(core::wrapName(e.value), std::string(e.name));
        EXPECT_EQ(*core::valueOf(core::kWrapNames, e.name), e.value);
    }
    ASSERT_EQ(std::size(core::kFilterNames), 6u);
    for (size_t i = 0; i < std::size(core::kFilterNames); ++i) {
        const auto& e = core::kFilterNames[i];
        EXPECT_EQ(core::filterName(e.value), std::string(e.name));
        EXPECT_EQ(core::isMipmapped(e.value), i >= core::kMagnificationFilterCount) << e.name;
    }
    for (const auto& e : core::kSpecularModelNames) {
        const core::Scene s = fromText(std::string(R"({ "specular_model": ")") + e.name + "\" }");
        EXPECT_EQ(s.specularModel, e.value);
        EXPECT_EQ(core::specularModelName(e.value), std::string(e.name));
    }
    for (const auto& e : core::kShadingModeNames) EXPECT_EQ(core::parseShadingMode(e.name), e.value);
    EXPECT_EQ(core::valueOf(core::kWrapNames, "clamp"), nullptr);
    EXPECT_NE(errorOf(R"({ "specular_model": "cook-torrance" })").find("phong, blinn-phong"), std::string::npos)
        << errorOf(R"({ "specular_model": "cook-torrance" })");
}
