#pragma once
// The scene model: plain data that both renderers consume without re-reading or re-tessellating.
// Everything is in world space; transforms are baked into the meshes by the loader.
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"
#include "core/material.h"
#include "core/mesh.h"
#include "core/obj.h"
#include "core/shading.h"
#include "core/shapes.h"
#include "core/texture.h"

namespace core {


// An analytic sphere for the `exact` mode: the object-space sphere |p - center| = radius seen
// through worldFromObject (so a non-uniform scale gives an ellipsoid).
struct AnalyticSphere {
    glm::vec3 center{0};         // object space
    float radius = 1;            // object space
    glm::mat4 worldFromObject{1};
};

// An analytic torus for the `exact` mode: the object-space torus around +Y (core::makeTorus's
// surface, major radius R to the tube's centre line, minor radius r) seen through worldFromObject.
struct AnalyticTorus {
    float majorRadius = 1;       // object space
    float minorRadius = 0.25f;   // object space
    glm::mat4 worldFromObject{1};
};

// An analytic cylinder for the `exact` mode: core::makeCylinder's surface (axis +Y, centred,
// |y| <= height / 2), with its two discs when caps is true, seen through worldFromObject.
struct AnalyticCylinder {
    float radius = 1;            // object space
    float height = 2;            // object space
    bool caps = true;
    glm::mat4 worldFromObject{1};
};

// One parameter of a generated shape or mesh as the loader resolved it (defaults filled in), under
// its scene-file key: numbers (`columns` > 0: rows of that many, e.g. a quad's four corners), a
// boolean (cylinder caps) or text (a mesh's file and normal mode). For `info --json`
// (shapeParameters).
struct ShapeParameter {
    std::string key;
    std::vector<double> numbers;
    int columns = 0;             // 0: one number, or a flat vector when numbers has several
    bool isBool = false;         // numbers[0] is 0 or 1
    std::string text;            // set for text parameters (numbers empty)
};

struct Object {
    Shape shape = Shape::Mesh;
    ShapeParams params;          // the shape's parameters as read (defaults filled in)
    std::string source;          // for meshes: the OBJ path as written in the scene; else empty
    Mesh mesh;                   // world space
    std::optional<AnalyticSphere> sphere; // set for shape "sphere"
    std::optional<AnalyticTorus> torus;   // set for shape "torus"
    std::optional<AnalyticCylinder> cylinder; // set for shape "cylinder"
    int material = -1;           // the object's material when it has one for all triangles, else -1
    glm::mat4 worldFromObject{1}; // the scene's transform (identity without one), baked into mesh
};

// An object's parameters under their scene-file keys, in scene-file order (the shape's own keys;
// a mesh's file and normal mode).
std::vector<ShapeParameter> shapeParameters(const Object& object);

struct Scene {
    std::filesystem::path file;  // the scene file it was loaded from (empty when built in code)
    // Every file the loader read: the scene file, texture files, OBJ, MTL and map_Kd files. Outputs
    // are checked against these (core::checkNotOverwritingInput) so no render overwrites its input.
    std::vector<std::filesystem::path> inputs;
    int width = 800;             // pixels
    int height = 600;            // pixels
    glm::vec3 background{0};     // linear RGB
    Camera camera;
    SpecularModel specularModel = SpecularModel::Phong;
    bool twoSided = true;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Light> lights;
    std::vector<Object> objects;  // object id in AOVs = index + 1

    size_t triangleCount() const;
    size_t vertexCount() const;
    Bounds worldBounds() const;
};

// Limits checked before allocating (each an exit-2 error naming the limit).
inline constexpr int kMaxImageSize = 16384;      // width and height, pixels
inline constexpr int kMaxTextureSize = 16384;    // width and height, texels
inline constexpr double kMaxAnisotropy = 16;      // a texture's max_anisotropy, 1 .. this
inline constexpr size_t kMaxLights = 4096;
inline constexpr size_t kMaxTessellation = 1 << 16; // segments, rings, subdivisions per shape
// The numbers both renderers can use (docs/hardening.md, "Numbers a scene may hold", derives them):
inline constexpr double kMaxCoordinate = 1e12;   // |x| of every world-space point, length, scale
inline constexpr double kMinLength = 1e-9;       // lengths, scales, direction lengths, near
inline constexpr double kMaxFar = 1e13;          // camera far plane
inline constexpr double kMinFovy = 0.01;         // degrees
inline constexpr double kMaxColor = 1e6;         // colour components, light intensity, texels
inline constexpr double kMaxExponent = 1e6;      // shininess, spot exponent
inline constexpr double kMinAttenuation = 1e-6;  // each attenuation factor is 0 or within these
inline constexpr double kMaxAttenuation = 1e6;
inline constexpr double kMaxUv = 65536;          // |s|, |t| of texture coordinates a scene gives
inline constexpr int kMaxJsonDepth = 64;         // nested arrays and objects in a scene or bench JSON file
inline constexpr size_t kMaxNameLength = 256;    // characters of a material name
// nearestKey's "did you mean": words up to this length, and a bound on the edit-distance work
// (table cells) of one search.
inline constexpr size_t kMaxSuggestLength = 64;
inline constexpr size_t kMaxSuggestWork = size_t(1) << 22;

// Loads and validates a scene file (JSON with // and /* */ comments). Strict: unknown keys, wrong
// types, out-of-range values, dangling names and missing files throw core::Error with
// "FILE: /json/path: what" and, for unknown keys, the nearest valid key.
Scene loadScene(const std::filesystem::path& file);
// The files scenes read (texture images, OBJ files with their MTL and maps), each read once and
// handed to every load given this cache: bench loads each job's scene twice (every one checked
// before any job runs, then the one a job renders) and the jobs of a sweep read the same files.
// Keeps what it read until destroyed; safe to share between threads. A file is read again only
// when a load asks for it with other options (colour space, normals, MTL) or a lower triangle limit.
class SceneFileCache {
public:
    Texture texture(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace);
    ObjData obj(const std::filesystem::path& file, const ObjLoadOptions& options);
    size_t reads() const; // files read (not found in the cache) so far

private:
    mutable std::mutex mutex_;
    std::map<std::pair<std::filesystem::path, int>, Texture> textures_;
    std::map<std::tuple<std::filesystem::path, int, bool>, ObjData> objs_;
    size_t reads_ = 0;
};

// The same from text already in memory; relative paths resolve against baseDir and messages name
// `displayName`. With `files`, texture and OBJ files come from (and go into) that cache.
Scene loadSceneFromText(std::string_view text, const std::filesystem::path& displayName,
                        const std::filesystem::path& baseDir, SceneFileCache* files = nullptr);

// Overrides the image size (the CLI's --width/--height); checks the limits.
void setImageSize(Scene& scene, int width, int height);

// The nearest of `candidates` to `word` by edit distance, or "" when none is close enough.
std::string nearestKey(std::string_view word, const std::vector<std::string>& candidates);

// The material objects get when they name none: the spec's defaults, named "(default)";
// appended to scene.materials on first use. Returns its index.
int defaultMaterialIndex(Scene& scene);

// Merges what core::loadObj read into the scene: its materials (the default one shared) and
// textures appended, its files added to the inputs; returns its mesh with scene material
// indices, all `materialOverride` when given.
Mesh mergeObj(Scene& scene, ObjData data, std::optional<int> materialOverride);

// Bytes a scene may count on per triangle: the scene's mesh data plus the renderers' copies
// (Embree BVH, GL buffers), an upper estimate used to refuse scenes before allocating.
inline constexpr size_t kBytesPerTriangle = 256;
// Bytes of memory available to this process now (MemAvailable, capped by a cgroup limit).
size_t availableMemoryBytes();

} // namespace core
