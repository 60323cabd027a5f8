// Every shipped scene through the real executable: `info` succeeds and reports the triangles the
// loader makes; `ray` writes an EXR of the asked size; `raster` renders flat, gouraud and phong
// through EGL and through GLFW (on an Xvfb server this test starts). The scenes are globbed when
// the test runs, so a scene added to scenes/ is covered without touching this file.
//
// What is asserted beyond "exit 0": each image has the asked size, finite values, covered pixels
// and more than one colour; the three raster modes see the same geometry (identical object ids
// and depths, since only shading differs); EGL and GLFW give bit-identical images (same llvmpipe,
// same FBO path); and `info` prints the same triangle count as loading the scene here.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "test_support.h"

namespace {

using testutil::q;
using testutil::readFile;

namespace fs = std::filesystem;

const std::string kExe = SHADEDIFF_EXE;
constexpr int kWidth = 160; // small: the whole test stays well under a minute on 2 cores
constexpr int kHeight = 120;

// Runs a shell command with stdout+stderr into `log`; returns the exit status.
int run(const std::string& command, const fs::path& log, std::string* output) {
    int status = std::system((command + " > " + q(log) + " 2>&1").c_str());
    *output = readFile(log);
    if (status == -1) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// An Xvfb server for the GLFW runs, on a display number it picks itself (-displayfd), stopped by
// the destructor (by its pid: only the process this test started). -noreset: by default Xvfb resets
// when its last client disconnects and drops a client that connects during the reset; with two
// workers sharing the server that happens (9 of 1200 connections from four parallel xdpyinfo
// loops failed without the flag, none with it).
struct Xvfb {
    pid_t pid = -1;
    std::string display; // ":N", empty when it could not start
    std::string error;

    Xvfb() {
        int fds[2];
        if (pipe(fds) != 0) {
            error = "pipe failed";
            return;
        }
        pid = fork();
        if (pid == 0) {
            close(fds[0]);
            int devnull = open("/dev/null", O_WRONLY);
            if (devnull >= 0) {
                dup2(devnull, 1);
                dup2(devnull, 2);
            }
            std::string fd = std::to_string(fds[1]);
            execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "640x480x24", "-nolisten", "tcp",
                   "-noreset", static_cast<char*>(nullptr));
            _exit(127);
        }
        close(fds[1]);
        if (pid < 0) {
            close(fds[0]);
            error = "fork failed";
            return;
        }
        // Xvfb writes the display number followed by a newline once it accepts connections.
        std::string number;
        char c;
        while (read(fds[0], &c, 1) == 1 && c != '\n')
            number += c;
        close(fds[0]);
        if (number.empty()) {
            int status = 0;
            waitpid(pid, &status, 0);
            pid = -1;
            error = "Xvfb did not start (apt-get install xvfb); GLFW needs an X display";
            return;
        }
        display = ":" + number;
    }
    // Whether the server is still running, for a failure message: a GLFW run that could not open
    // the display then says whether the server had gone.
    std::string state() {
        if (pid <= 0) return "the test's Xvfb is not running";
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid) {
            pid = -1;
            return "the test's Xvfb on " + display + " has exited";
        }
        return "the test's Xvfb on " + display + " is still running";
    }
    ~Xvfb() {
        if (pid > 0) {
            kill(pid, SIGTERM);
            int status = 0;
            waitpid(pid, &status, 0);
        }
    }
};

// What makes an image "rendered": the asked size, finite values, some covered pixels (A = 1) and
// more than one colour. Returns "" when it holds, else what is wrong.
std::string checkRendered(const core::Image& im, const std::string& what) {
    if (im.width != kWidth || im.height != kHeight)
        return what + ": size " + std::to_string(im.width) + " x " + std::to_string(im.height) +
               ", expected " + std::to_string(kWidth) + " x " + std::to_string(kHeight);
    int r = im.channelIndex("R"), g = im.channelIndex("G"), b = im.channelIndex("B"),
        a = im.channelIndex("A");
    if (r < 0 || g < 0 || b < 0 || a < 0 || im.channelIndex("object.id") < 0)
        return what + ": missing R, G, B, A or object.id";
    for (float v : im.pixels)
        if (!std::isfinite(v)) return what + ": a non-finite value";
    size_t covered = 0;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
            covered += im.at(x, y, a) > 0.5f;
            const int ch[3] = {r, g, b};
            for (int k = 0; k < 3; ++k) {
                lo[k] = std::min(lo[k], im.at(x, y, ch[k]));
                hi[k] = std::max(hi[k], im.at(x, y, ch[k]));
            }
        }
    if (covered == 0) return what + ": no pixel sees a surface";
    float spread = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    if (!(spread > 1e-3f)) return what + ": one flat colour (spread " + std::to_string(spread) + ")";
    return "";
}

// Values of one channel, for comparing images channel by channel.
std::vector<float> channel(const core::Image& im, const std::string& name) {
    std::vector<float> out;
    int c = im.channelIndex(name);
    if (c < 0) return out;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x)
            out.push_back(im.at(x, y, c));
    return out;
}

using testutil::kSanitized;

// Everything this test checks on one scene; failures collected as text (workers run in threads).
std::vector<std::string> checkScene(const fs::path& scene, const fs::path& dir, const std::string& display) {
    std::vector<std::string> fails;
    const std::string name = scene.stem().string();
    fs::create_directories(dir);
    const fs::path log = dir / "log.txt";
    std::string out;
    const std::string size = " --width " + std::to_string(kWidth) + " --height " + std::to_string(kHeight);

    // info: exit 0 and the loader's triangle count.
    if (int rc = run(q(kExe) + " info " + q(scene), log, &out); rc != 0) {
        fails.push_back(name + ": info exit " + std::to_string(rc) + ": " + out);
        return fails; // nothing else can work on a scene info refuses
    }
    core::Scene loaded = core::loadScene(scene);
    std::smatch m;
    if (!std::regex_search(out, m, std::regex("\ntriangles: ([0-9]+)\n")) ||
        std::stoull(m[1].str()) != loaded.triangleCount())
        fails.push_back(name + ": info does not print 'triangles: " + std::to_string(loaded.triangleCount()) +
                        "':\n" + out);
    if (loaded.triangleCount() == 0) fails.push_back(name + ": the scene has no triangles");
    // A material's texture number is the one the texture list gives it (from 0, as info --json).
    for (const core::Material& mat : loaded.materials) {
        if (mat.texture < 0) continue;
        const std::string k = std::to_string(mat.texture), tex = loaded.textures[size_t(mat.texture)].name;
        if (out.find("  " + mat.name + ": ") == std::string::npos ||
            out.find(", texture " + k + " (" + tex + ")\n") == std::string::npos ||
            out.find("\n  " + k + " " + tex + ": ") == std::string::npos)
            fails.push_back(name + ": info does not number material " + mat.name + "'s texture " + k + " (" + tex +
                            ") as its texture list does:\n" + out);
    }

    auto image = [&](const std::string& what, const fs::path& file) -> std::optional<core::Image> {
        try {
            core::Image im = core::readImage(file);
            if (std::string e = checkRendered(im, name + ": " + what); !e.empty()) fails.push_back(e);
            return im;
        } catch (const core::Error& e) {
            fails.push_back(name + ": " + what + ": cannot read the output: " + e.what());
            return std::nullopt;
        }
    };

    // ray, the default (exact) mode.
    const fs::path ray = dir / "ray.exr";
    if (int rc = run(q(kExe) + " ray " + q(scene) + " -o " + q(ray) + size, log, &out); rc != 0)
        fails.push_back(name + ": ray exit " + std::to_string(rc) + ": " + out);
    else
        image("ray", ray);

    // raster: three modes, two backends.
    std::optional<core::Image> first;
    for (const char* mode : {"flat", "gouraud", "phong"}) {
        std::optional<core::Image> egl, glfw;
        for (const char* backend : {"egl", "glfw"}) {
            const bool isEgl = std::string(backend) == "egl";
            if (!isEgl && display.empty()) continue; // no X server: reported once by the caller
            // Under the sanitizers (the CI's second pass of this suite) GLFW draws phong only: what
            // they check is our memory, which the EGL runs cover in every mode; the Release pass
            // compares EGL and GLFW in every mode.
            if (!isEgl && kSanitized && std::string(mode) != "phong") continue;
            // and EGL skips gouraud (flat and phong keep the coverage and depth check below).
            if (isEgl && kSanitized && std::string(mode) == "gouraud") continue;
            const fs::path file = dir / (std::string(mode) + "-" + backend + ".exr");
            std::string env = isEgl ? "env -u DISPLAY " : "env DISPLAY=" + display + " ";
            std::string cmd = env + q(kExe) + " raster " + q(scene) + " -o " + q(file) + " --shading " +
                              mode + " --backend " + backend + size;
            std::string what = std::string("raster ") + mode + " " + backend;
            if (int rc = run(cmd, log, &out); rc != 0) {
                fails.push_back(name + ": " + what + " exit " + std::to_string(rc) + ": " + out);
                continue;
            }
            (isEgl ? egl : glfw) = image(what, file);
        }
        if (egl && glfw && (egl->channels != glfw->channels || egl->pixels != glfw->pixels))
            fails.push_back(name + ": raster " + mode + ": EGL and GLFW images differ");
        // Only shading differs between the modes: coverage and depth must be identical.
        if (egl && !first)
            first = egl;
        else if (egl && first)
            for (const char* layer : {"object.id", "depth.Z"})
                if (channel(*egl, layer) != channel(*first, layer))
                    fails.push_back(name + ": raster " + mode + ": layer " + layer + " differs from flat's");
    }
    return fails;
}

TEST(CliScenes, EverySceneLoadsRaysAndRastersInEveryModeAndBackend) {
    std::vector<fs::path> scenes;
    for (const auto& e : fs::directory_iterator(SHADEDIFF_SCENES))
        if (e.is_regular_file() && e.path().extension() == ".json") scenes.push_back(e.path());
    std::sort(scenes.begin(), scenes.end());
    ASSERT_FALSE(scenes.empty()) << "no scenes/*.json in " << SHADEDIFF_SCENES;

    Xvfb xvfb;
    EXPECT_FALSE(xvfb.display.empty()) << xvfb.error;

    const fs::path root = fs::temp_directory_path() / ("shadediff_cli_scenes_" + std::to_string(getpid()));
    fs::remove_all(root);

    // Two workers: most of each run is process start-up and GL context creation, not rendering.
    std::mutex mutex;
    std::vector<std::string> fails;
    size_t next = 0;
    auto worker = [&] {
        for (;;) {
            size_t i;
            {
                std::lock_guard<std::mutex> lock(mutex);
                if (next == scenes.size()) return;
                i = next++;
            }
            std::vector<std::string> f;
            try {
                f = checkScene(scenes[i], root / scenes[i].stem(), xvfb.display);
            } catch (const std::exception& e) {
                f.push_back(scenes[i].string() + ": " + e.what());
            }
            std::lock_guard<std::mutex> lock(mutex);
            fails.insert(fails.end(), f.begin(), f.end());
        }
    };
    std::thread a(worker), b(worker);
    a.join();
    b.join();
    fs::remove_all(root);

    for (const std::string& f : fails)
        ADD_FAILURE() << f << (f.find(" glfw ") != std::string::npos ? "\n(" + xvfb.state() + ")" : "");
    std::cout << "checked " << scenes.size() << " scenes: info, ray, raster flat/gouraud/phong x egl/glfw"
              << (kSanitized ? " (under the sanitizers: egl flat/phong, glfw phong)" : "") << "\n";
}

} // namespace
