// The rasterizer's phases, each on its own, for a ~1M-triangle scene at 1920x1080 (Mesa llvmpipe
// through EGL here): context creation, upload (buffers, textures, shader compilation), one frame
// per shading mode (the median of several frames on one context, after a warm-up frame that
// absorbs llvmpipe's lazy shader compilation), and the readback of every AOV.
//   build-*/bench/gl_raster_bench   (docs/performance.md, "Rasterizer")
#include <memory>

#include <benchmark/benchmark.h>

#include "core/shapes.h"
#include "gl/context.h"
#include "gl/renderer.h"

namespace {

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;

// A 1,000,000-triangle sphere (1000 segments x 501 rings) filling about a third of the frame,
// under one light of each type.
const core::Scene& benchScene() {
    static const core::Scene scene = [] {
        core::Scene s;
        s.width = kWidth;
        s.height = kHeight;
        s.camera.eye = {0, 0.5f, 3.2f};
        s.camera.target = {0, 0, 0};
        core::Material m;
        m.ambient = {0.1f, 0.05f, 0.05f};
        m.diffuse = {0.7f, 0.2f, 0.2f};
        m.specular = {0.8f, 0.8f, 0.8f};
        m.shininess = 64;
        s.materials = {m};
        core::Object o;
        o.shape = core::Shape::Sphere;
        o.mesh = core::makeSphere({0, 0, 0}, 1.0f, 1000, 501);
        o.mesh.materials.assign(o.mesh.triangleCount(), 0);
        o.material = 0;
        s.objects = {std::move(o)};
        core::Light ambient, point, spot, distant;
        ambient.type = core::LightType::Ambient;
        ambient.color = glm::vec3(0.1f);
        point.type = core::LightType::Point;
        point.position = {2, 3, 2};
        point.attenuation = {1, 0.09f, 0.032f};
        spot.type = core::LightType::Spot;
        spot.position = {0, 4, 0};
        spot.direction = {0, -1, 0};
        spot.innerAngle = 10;
        spot.outerAngle = 20;
        distant.type = core::LightType::Distant;
        distant.direction = {-1, -1, -1};
        distant.diffuse = distant.specular = glm::vec3(0.4f);
        s.lights = {ambient, point, spot, distant};
        for (auto& l : s.lights) core::finalizeLight(l);
        return s;
    }();
    return scene;
}

// One context and one upload shared by the frame and readback benchmarks (made after
// BM_Context has run: EGL contexts in one process are made one at a time).
struct Shared {
    gl::Context context{gl::Backend::Egl};
    gl::SceneRenderer renderer{benchScene(), kWidth, kHeight};
};
Shared& shared() {
    static Shared s;
    return s;
}

void BM_Context(benchmark::State& state) {
    for (auto _ : state) {
        gl::Context ctx(gl::Backend::Egl);
        benchmark::DoNotOptimize(ctx.renderer().data());
    }
}
BENCHMARK(BM_Context)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_Upload(benchmark::State& state) {
    gl::Context ctx(gl::Backend::Egl);
    const core::Scene& scene = benchScene();
    for (auto _ : state) {
        gl::SceneRenderer renderer(scene, kWidth, kHeight);
        gl::SceneRenderer::finish();
    }
    state.counters["triangles"] = double(scene.objects[0].mesh.triangleCount());
}
BENCHMARK(BM_Upload)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

void frame(benchmark::State& state, core::ShadingMode mode) {
    Shared& s = shared();
    gl::FrameParams params;
    params.shading = mode;
    params.camera = benchScene().camera;
    s.renderer.draw(params); // warm-up: llvmpipe compiles the shader variant on first use
    gl::SceneRenderer::finish();
    for (auto _ : state) {
        s.renderer.draw(params);
        gl::SceneRenderer::finish();
    }
}
void BM_FrameFlat(benchmark::State& state) { frame(state, core::ShadingMode::Flat); }
void BM_FrameGouraud(benchmark::State& state) { frame(state, core::ShadingMode::Gouraud); }
void BM_FramePhong(benchmark::State& state) { frame(state, core::ShadingMode::Phong); }
BENCHMARK(BM_FrameFlat)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_FrameGouraud)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_FramePhong)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(7)->ReportAggregatesOnly(true);

void BM_Readback(benchmark::State& state) {
    Shared& s = shared();
    for (auto _ : state) {
        core::Frame f = s.renderer.readback();
        benchmark::DoNotOptimize(f.color.data());
    }
}
BENCHMARK(BM_Readback)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(5)->ReportAggregatesOnly(true);

} // namespace

BENCHMARK_MAIN();
