// The ray caster's primary-ray throughput against bare Embree loops, in one run, on one scene and
// camera (docs/performance.md, "Ray caster"):
//   (a) BM_Intersect1     rtcIntersect1 per pixel centre, no shading
//   (b) BM_Intersect16    the same rays as coherent 16-wide packets (4x4 pixel blocks,
//                         RTC_INTERSECT_CONTEXT_FLAG_COHERENT), no shading
//   (c) BM_RenderPhong    rt::render at --shading phong, render phase only (BVH build excluded),
//                         /0 colour only (as for a PNG), /1 every AOV (as for an EXR)
//   (c)/(b) BM_RenderOverBare  the two frame by frame, alternating: the median ratio of 15 pairs
//   (e) BM_RenderExactAnalytic  rt::render at --shading exact on bench/tools/primary_scene.json
//                         (core's `sphere`, which `exact` traces as the analytic sphere; /1 and /2
//                         a torus and a cylinder in its place), colour only
// (a) and (b) run over the renderer's TBB tiles (16x16 pixels) and build their BVH once, on their
// own device, with the renderer's settings (robust scene flag, default build quality, buffers shared
// with core's mesh); a memory monitor on that device gives the BVH's bytes. Every figure is
// `Mrays` (primary rays per second / 1e6, wall clock: TBB's workers do the work).
//
// The scene: $SHADEDIFF_BENCH_SCENE when set (bench/tools/make_bench_scene.py's bench_scene.json,
// loaded through core::loadScene: the OBJ that Embree's viewer reads too), otherwise the file the
// generator starts from, bench/tools/primary_scene.json: the same camera, material and lights with
// core's `sphere` shape of the same 1000 segments x 501 rings (1,000,000 triangles) in place of the
// OBJ, so the benchmark needs no generated files.
//
//   SHADEDIFF_BENCH_SCENE=/tmp/b/bench_scene.json build-*/bench/rt_primary_bench
//     [--benchmark_repetitions=5 --benchmark_enable_random_interleaving=true]
// (bench/rt_whole_process.sh runs exactly that, then the whole process and Embree's viewer.)
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/scene.h"
#include "rt/render.h"

namespace {

const core::Scene& benchScene() {
    static const core::Scene scene = [] {
        const char* path = std::getenv("SHADEDIFF_BENCH_SCENE");
        if (path && *path) {
            std::fprintf(stderr, "scene: %s\n", path);
            return core::loadScene(path);
        }
        // The generator's scene with core's sphere in place of the OBJ (same tessellation counts).
        std::fprintf(stderr, "scene: procedural (set SHADEDIFF_BENCH_SCENE for the generated OBJ)\n");
        return core::loadScene(std::string(SHADEDIFF_SOURCE_DIR) + "/bench/tools/primary_scene.json");
    }();
    return scene;
}

// Bytes Embree's device holds: its memory monitor sums allocations minus frees.
std::atomic<int64_t> gEmbreeBytes{0};
bool monitorBytes(void*, ssize_t bytes, bool) {
    gEmbreeBytes += int64_t(bytes);
    return true;
}

// A bare Embree scene over the bench mesh(es): what rt::EmbreeScene does for the phong mode.
struct BareEmbree {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    int64_t bvhBytes = 0;

    BareEmbree() {
        const core::Scene& s = benchScene();
        device = rtcNewDevice(nullptr);
        rtcSetDeviceMemoryMonitorFunction(device, monitorBytes, nullptr);
        int64_t before = gEmbreeBytes.load();
        scene = rtcNewScene(device);
        rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST); // watertight traversal, as the renderer
        for (const core::Object& obj : s.objects) {
            const core::Mesh& m = obj.mesh;
            if (m.triangleCount() == 0) continue;
            const void* vertices = m.positions.data(); // padded by core::Positions, as the renderer shares it
            RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
            rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices, 0,
                                       sizeof(glm::vec3), m.positions.size());
            rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m.triangles.data(), 0,
                                       sizeof(glm::uvec3), m.triangles.size());
            rtcCommitGeometry(g);
            rtcAttachGeometry(scene, g);
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(scene);
        bvhBytes = gEmbreeBytes.load() - before;
        if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
            std::fprintf(stderr, "rt_primary_bench: Embree failed to build the scene\n");
            std::exit(1);
        }
    }
    ~BareEmbree() {
        rtcReleaseScene(scene);
        rtcReleaseDevice(device);
    }
};

BareEmbree& bare() {
    static BareEmbree b;
    return b;
}

// The pinhole of core::cameraRay with the basis computed once, in float: the cheapest honest
// ray generation, so that (a) and (b) are a floor for what the renderer spends outside Embree.
struct Pinhole {
    glm::vec3 eye, f, s, u;
    float tanHalf, aspect, near, far;
    int width, height;
    explicit Pinhole(const core::Scene& sc)
        : eye(sc.camera.eye), f(glm::normalize(sc.camera.target - sc.camera.eye)),
          s(glm::normalize(glm::cross(f, sc.camera.up))), u(glm::cross(s, f)),
          tanHalf(std::tan(glm::radians(sc.camera.fovy) * 0.5f)), aspect(float(sc.width) / float(sc.height)),
          near(sc.camera.near), far(sc.camera.far), width(sc.width), height(sc.height) {}
    // Unit direction through the centre of pixel (x, y); tScale = 1 / cos(angle to the axis).
    glm::vec3 dir(int x, int y, float& tScale) const {
        float ndcX = 2.0f * (float(x) + 0.5f) / float(width) - 1.0f;
        float ndcY = 1.0f - 2.0f * (float(y) + 0.5f) / float(height);
        glm::vec3 d = f + s * (ndcX * tanHalf * aspect) + u * (ndcY * tanHalf);
        tScale = glm::length(d);
        return d / tScale;
    }
};

constexpr int kTile = 16; // the renderer's tile: 4x4 blocks of 4x4 pixels

// Runs body(x0, y0, x1, y1, hits) over the image's tiles in parallel; returns the hit count.
template <class Body>
uint64_t forEachTile(const Pinhole& cam, Body body) {
    const int tilesX = (cam.width + kTile - 1) / kTile, tilesY = (cam.height + kTile - 1) / kTile;
    std::atomic<uint64_t> hits{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY), [&](const tbb::blocked_range<int>& r) {
        uint64_t local = 0;
        for (int t = r.begin(); t != r.end(); ++t) {
            int x0 = (t % tilesX) * kTile, y0 = (t / tilesX) * kTile;
            body(x0, y0, std::min(x0 + kTile, cam.width), std::min(y0 + kTile, cam.height), local);
        }
        hits += local;
    });
    return hits.load();
}

void setCounters(benchmark::State& state, double rays, uint64_t hits) {
    state.counters["Mrays"] = benchmark::Counter(rays * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["hit%"] = 100.0 * double(hits) / rays;
}

// One frame of trace(scene, cam, ctx, x0, y0, x1, y1, hits) over every tile of the pixels, on
// Embree's scene without the renderer's data; ctx is fresh for each tile (flagged coherent when
// asked). Returns the hit count.
template <class Trace>
uint64_t bareFrame(RTCScene scene, const Pinhole& cam, bool coherent, Trace&& trace) {
    return forEachTile(cam, [&](int x0, int y0, int x1, int y1, uint64_t& local) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        trace(scene, cam, ctx, x0, y0, x1, y1, local);
    });
}

// Times bareFrame over the bench scene's pixels.
template <class Trace>
void benchPrimaryRays(benchmark::State& state, bool coherent, Trace&& trace) {
    const core::Scene& sc = benchScene();
    RTCScene scene = bare().scene;
    const Pinhole cam(sc);
    uint64_t hits = 0;
    for (auto _ : state) {
        hits = bareFrame(scene, cam, coherent, trace);
        benchmark::DoNotOptimize(hits);
    }
    setCounters(state, double(sc.width) * double(sc.height), hits);
}

// (a) One rtcIntersect1 per pixel centre.
void BM_Intersect1(benchmark::State& state) {
    benchPrimaryRays(state, false, [](RTCScene scene, const Pinhole& cam, RTCIntersectContext& ctx, int x0, int y0,
                                      int x1, int y1, uint64_t& local) {
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                float scale;
                glm::vec3 d = cam.dir(x, y, scale);
                RTCRayHit rh;
                rh.ray.org_x = cam.eye.x, rh.ray.org_y = cam.eye.y, rh.ray.org_z = cam.eye.z;
                rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
                rh.ray.tnear = cam.near * scale;
                rh.ray.tfar = cam.far * scale;
                rh.ray.time = 0.0f;
                rh.ray.mask = ~0u;
                rh.ray.id = 0;
                rh.ray.flags = 0;
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(scene, &ctx, &rh);
                local += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
    });
}

// (b)'s tile: the rays of pixels [x0, x1) x [y0, y1), a 4x4 pixel block per coherent rtcIntersect16.
void traceCoherent16(RTCScene scene, const Pinhole& cam, RTCIntersectContext& ctx, int x0, int y0, int x1, int y1,
                     uint64_t& local) {
    for (int by = y0; by < y1; by += 4)
        for (int bx = x0; bx < x1; bx += 4) {
            alignas(64) RTCRayHit16 rh;
            alignas(64) int valid[16];
            for (int k = 0; k < 16; ++k) {
                int x = bx + k % 4, y = by + k / 4;
                valid[k] = (x < x1 && y < y1) ? -1 : 0;
                float scale = 1;
                glm::vec3 d = valid[k] ? cam.dir(x, y, scale) : glm::vec3(0, 0, -1);
                rh.ray.org_x[k] = cam.eye.x, rh.ray.org_y[k] = cam.eye.y, rh.ray.org_z[k] = cam.eye.z;
                rh.ray.dir_x[k] = d.x, rh.ray.dir_y[k] = d.y, rh.ray.dir_z[k] = d.z;
                rh.ray.tnear[k] = cam.near * scale;
                rh.ray.tfar[k] = cam.far * scale;
                rh.ray.time[k] = 0.0f;
                rh.ray.mask[k] = ~0u;
                rh.ray.id[k] = unsigned(k);
                rh.ray.flags[k] = 0;
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, scene, &ctx, &rh);
            for (int k = 0; k < 16; ++k) local += valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        }
}

// (b) The same rays, a 4x4 pixel block per coherent rtcIntersect16.
void BM_Intersect16(benchmark::State& state) { benchPrimaryRays(state, true, traceCoherent16); }

// (c) The renderer at phong; the iteration time is its render phase without the frame's allocation
// (stats.renderSeconds - stats.frameSeconds: tracing, shading and writing the pixels), so neither
// the BVH build that rt::render does on every call nor the first touch of the fresh frame's pages
// (reported as frame_s) is counted.
void BM_RenderPhong(benchmark::State& state) {
    const core::Scene& sc = benchScene();
    rt::RenderOptions options;
    options.shading = core::ShadingMode::Phong;
    options.progress = false;
    options.allLayers = state.range(0) != 0;
    uint64_t rays = 0, hits = 0;
    double build = 0, frameAlloc = 0, whole = 0;
    for (auto _ : state) {
        rt::RenderStats stats;
        core::Frame frame = rt::render(sc, options, &stats);
        state.SetIterationTime(stats.renderSeconds - stats.frameSeconds);
        rays = stats.rays;
        build = stats.buildSeconds;
        frameAlloc = stats.frameSeconds;
        whole += stats.renderSeconds;
        hits = uint64_t(std::count_if(frame.color.begin(), frame.color.end(), [](const glm::vec4& c) { return c.a > 0; }));
        benchmark::DoNotOptimize(frame.color.data());
    }
    setCounters(state, double(rays), hits);
    state.counters["build_s"] = build;
    state.counters["frame_s"] = frameAlloc;
    // Mrays over the whole render phase, the frame's allocation included (what renderSeconds was
    // before it was split out: the figure to hold against builds of earlier commits).
    state.counters["Mrays_whole"] = double(rays) * double(state.iterations()) / whole * 1e-6;
}

// (c) / (b) frame by frame: kPairs pairs of one (b) frame and one (c) render of colour only (its
// render phase, as BM_RenderPhong times it), the order within a pair alternating; the counters are
// the median of the pairs' throughput ratios (c) / (b) and the lowest and highest. Frames a fraction
// of a second apart share the host's state, which on a shared machine drifts between the seconds
// that BM_Intersect16 and BM_RenderPhong run apart: the ratio of this benchmark moves less than
// theirs.
void BM_RenderOverBare(benchmark::State& state) {
    constexpr int kPairs = 15;
    const core::Scene& sc = benchScene();
    RTCScene scene = bare().scene;
    const Pinhole cam(sc);
    rt::RenderOptions options;
    options.shading = core::ShadingMode::Phong;
    options.progress = false;
    options.allLayers = false;
    std::vector<double> ratios;
    for (auto _ : state) {
        ratios.clear();
        for (int i = 0; i < kPairs; ++i) {
            double bareSeconds = 0, renderSeconds = 0, renderRays = 0;
            auto bareLoop = [&] {
                const auto t0 = std::chrono::steady_clock::now();
                const uint64_t hits = bareFrame(scene, cam, true, traceCoherent16);
                benchmark::DoNotOptimize(hits);
                bareSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            };
            auto renderFrame = [&] {
                rt::RenderStats stats;
                const core::Frame frame = rt::render(sc, options, &stats);
                benchmark::DoNotOptimize(frame.color.data());
                renderSeconds = stats.renderSeconds - stats.frameSeconds;
                renderRays = double(stats.rays);
            };
            if (i % 2) {
                renderFrame();
                bareLoop();
            } else {
                bareLoop();
                renderFrame();
            }
            const double bareRays = double(sc.width) * double(sc.height);
            ratios.push_back((renderRays / renderSeconds) / (bareRays / bareSeconds));
        }
    }
    std::sort(ratios.begin(), ratios.end());
    state.counters["c_over_b"] = ratios[ratios.size() / 2];
    state.counters["c_over_b_lo"] = ratios.front();
    state.counters["c_over_b_hi"] = ratios.back();
}

// (e) An analytic shape at `exact`, colour only, render phase: /shape:0 the procedural scene's
// sphere, /1 a torus (major radius 0.8, minor 0.3) and /2 a capped cylinder (radius 0.7, height
// 1.6) in its place, with the same camera, material and lights.
void BM_RenderExactAnalytic(benchmark::State& state) {
    static const std::string text = [] {
        std::ifstream in(std::string(SHADEDIFF_SOURCE_DIR) + "/bench/tools/primary_scene.json");
        return std::string(std::istreambuf_iterator<char>(in), {});
    }();
    const std::string sphere = R"("shape": "sphere", "center": [0, 0, 0], "radius": 1, "segments": 1000, "rings": 501)";
    const std::string shapes[3] = {sphere, R"("shape": "torus", "major_radius": 0.8, "minor_radius": 0.3)",
                                   R"("shape": "cylinder", "radius": 0.7, "height": 1.6)"};
    const size_t at = text.find(sphere);
    if (at == std::string::npos) {
        state.SkipWithError("bench/tools/primary_scene.json no longer has the sphere this benchmark replaces");
        return;
    }
    std::string sceneText = text;
    sceneText.replace(at, sphere.size(), shapes[state.range(0)]);
    const core::Scene sc = core::loadSceneFromText(sceneText, "primary_scene.json", SHADEDIFF_SOURCE_DIR "/bench/tools");
    rt::RenderOptions options;
    options.shading = core::ShadingMode::Exact;
    options.progress = false;
    options.allLayers = false;
    uint64_t rays = 0, hits = 0;
    for (auto _ : state) {
        rt::RenderStats stats;
        core::Frame frame = rt::render(sc, options, &stats);
        state.SetIterationTime(stats.renderSeconds - stats.frameSeconds);
        rays = stats.rays;
        hits = uint64_t(std::count_if(frame.color.begin(), frame.color.end(), [](const glm::vec4& c) { return c.a > 0; }));
        benchmark::DoNotOptimize(frame.color.data());
    }
    setCounters(state, double(rays), hits);
}

// Sizes for docs/performance.md's memory bound: mesh vertex and index bytes, and the BVH.
void BM_SceneBytes(benchmark::State& state) {
    const core::Scene& sc = benchScene();
    double vertexBytes = 0, indexBytes = 0, otherBytes = 0;
    for (const core::Object& obj : sc.objects) {
        const core::Mesh& m = obj.mesh;
        vertexBytes += double(m.positions.size() * sizeof(glm::vec3) + m.normals.size() * sizeof(glm::vec3) +
                              m.uvs.size() * sizeof(glm::vec2));
        indexBytes += double(m.triangles.size() * sizeof(glm::uvec3));
        otherBytes += double(m.materials.size() * sizeof(uint32_t) + m.faceNormals.size() * sizeof(glm::vec3));
    }
    for (auto _ : state) benchmark::DoNotOptimize(vertexBytes);
    state.counters["triangles"] = double(sc.triangleCount());
    state.counters["vertices"] = double(sc.vertexCount());
    state.counters["vertex_MB"] = vertexBytes * 1e-6;
    state.counters["index_MB"] = indexBytes * 1e-6;
    state.counters["per_tri_MB"] = otherBytes * 1e-6; // materials + face normals (not in the bound)
    state.counters["bvh_MB"] = double(bare().bvhBytes) * 1e-6;
}

BENCHMARK(BM_SceneBytes)->Iterations(1);
BENCHMARK(BM_Intersect1)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_Intersect16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_RenderPhong)->ArgName("aovs")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseManualTime()->MinTime(1.0);
BENCHMARK(BM_RenderOverBare)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderExactAnalytic)->ArgName("shape")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseManualTime()->MinTime(1.0);

} // namespace

BENCHMARK_MAIN();
