// Context creation: EGL headless (no display needed), the auto rule, and the exit-3 report when
// a backend cannot give a context. GLFW on a real X server is exercised in gl_cli_test.cpp under
// xvfb-run.
#include <cstdlib>
#include <string>

#include "gl/context.h"
#include "gl/render.h"
#include "gl_test_support.h"

namespace {

// Removes DISPLAY for one test and restores it after.
struct NoDisplay {
    std::string saved;
    bool had = false;
    NoDisplay() {
        if (const char* d = std::getenv("DISPLAY")) {
            had = true;
            saved = d;
        }
        unsetenv("DISPLAY");
    }
    ~NoDisplay() {
        if (had) setenv("DISPLAY", saved.c_str(), 1);
    }
};

TEST(GlBackend, EglGivesA33CoreContextWithoutDisplay) {
    NoDisplay nd;
    gl::Context ctx(gl::Backend::Egl);
    EXPECT_EQ(ctx.backend(), "egl");
    EXPECT_FALSE(ctx.renderer().empty());
    int major = 0, minor = 0;
    ASSERT_EQ(std::sscanf(ctx.version().c_str(), "%d.%d", &major, &minor), 2) << ctx.version();
    EXPECT_GE(major * 10 + minor, 33) << ctx.version();
    EXPECT_NE(ctx.version().find("Core"), std::string::npos) << ctx.version();
    std::string why;
    EXPECT_TRUE(gl::available(gl::Backend::Egl, &why)) << why;
}

TEST(GlBackend, AutoWithoutDisplayPicksEgl) {
    NoDisplay nd;
    gl::RenderOptions o;
    o.backend = gl::Backend::Auto;
    gl::RenderStats stats;
    core::Frame f = gl::render(gltest::allLights(32, 24), o, &stats);
    EXPECT_EQ(stats.backend, "egl");
    EXPECT_EQ(f.width, 32);
    EXPECT_FALSE(stats.renderer.empty());
}

TEST(GlBackend, GlfwWithoutDisplayFailsWithExit3AndAdvice) {
    NoDisplay nd;
    try {
        gl::Context ctx(gl::Backend::Glfw);
        FAIL() << "GLFW made a context without a display";
    } catch (const core::Error& e) {
        std::string msg = e.what();
        EXPECT_EQ(e.exitCode(), core::kExitEnvironment);
        EXPECT_NE(msg.find("GLFW"), std::string::npos) << msg;
        EXPECT_NE(msg.find("xvfb-run"), std::string::npos) << msg;
        EXPECT_NE(msg.find("libegl-mesa0"), std::string::npos) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    }
    std::string why;
    EXPECT_FALSE(gl::available(gl::Backend::Glfw, &why));
    EXPECT_FALSE(why.empty());
}

TEST(GlBackend, RepeatedContextsGiveIdenticalImages) {
    NoDisplay nd;
    gl::RenderOptions o;
    o.backend = gl::Backend::Egl;
    core::Scene s = gltest::allLights(64, 48);
    core::Frame a = gl::render(s, o);
    core::Frame b = gl::render(s, o);
    ASSERT_EQ(a.color.size(), b.color.size());
    for (size_t i = 0; i < a.color.size(); ++i) ASSERT_EQ(a.color[i], b.color[i]) << i;
}

TEST(GlBackend, ParseBackend) {
    EXPECT_EQ(gl::parseBackend("auto"), gl::Backend::Auto);
    EXPECT_EQ(gl::parseBackend("egl"), gl::Backend::Egl);
    EXPECT_EQ(gl::parseBackend("glfw"), gl::Backend::Glfw);
    // The message names the setting as the caller spells it (--backend on the command line,
    // backend in Python), as core/limits.h's checks do.
    for (const char* what : {"--backend", "backend"}) {
        try {
            gl::parseBackend("vulkan", what);
            FAIL() << what;
        } catch (const core::Error& e) {
            EXPECT_EQ(e.exitCode(), core::kExitBadInput);
            EXPECT_EQ(std::string(e.what()), std::string(what) + ": unknown backend 'vulkan' (allowed: auto, egl, glfw)");
        }
    }
}

} // namespace
