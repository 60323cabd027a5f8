// GL 3.3 core contexts without a window system (EGL) or on a hidden GLFW window.
// libepoxy's GL header must come before the EGL and GLFW headers (it replaces the GL prototypes).
#include <epoxy/gl.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "gl/context.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "driver_pin.h"

namespace gl {
namespace {

// True when the space-separated extension list `list` holds `name` as a whole word.
bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
        bool startOk = p == list || p[-1] == ' ';
        bool endOk = p[n] == ' ' || p[n] == '\0';
        if (startOk && endOk) return true;
    }
    return false;
}

std::string eglErrorText(const char* call) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s failed (EGL error 0x%04X)", call, unsigned(eglGetError()));
    return buf;
}

// The GL version of the current context as major * 10 + minor, after checking it is 3.3 core.
bool checkCurrentContext(std::string& why) {
    int version = epoxy_gl_version();
    if (version < 33 || !epoxy_is_desktop_gl()) {
        why = "the context is GL " + std::to_string(version / 10) + "." + std::to_string(version % 10) +
              (epoxy_is_desktop_gl() ? "" : " ES") + ", not 3.3 core";
        return false;
    }
    return true;
}

// Mesa's libEGL prints a "libEGL warning" line on stderr for every driver it fails to load (four
// to seven with a broken LIBGL_DRIVERS_PATH) before our one line, which already names every
// attempt. Unless the user set EGL_LOG_LEVEL (debug shows them), only fatal messages are kept.
// Read by libEGL at its first message, so this runs before any EGL call.
void quietEglLog() { setenv("EGL_LOG_LEVEL", "fatal", 0); }

// The EGL client extensions and entry points the device platform needs, looked up once per use.
struct EglClient {
    const char* extensions = nullptr;
    PFNEGLGETPLATFORMDISPLAYEXTPROC getPlatformDisplay = nullptr;
    PFNEGLQUERYDEVICESEXTPROC queryDevices = nullptr;
    PFNEGLQUERYDEVICESTRINGEXTPROC queryDeviceString = nullptr;

    // False (with `why`) when libEGL cannot make platform displays at all.
    bool init(std::string& why) {
        quietEglLog();
        extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!extensions) {
            why = "EGL: no client extensions (libEGL without EGL_EXT_client_extensions)";
            return false;
        }
        // Through eglGetProcAddress, not libepoxy: epoxy's eglGetPlatformDisplay wrapper aborts
        // when no display exists yet.
        getPlatformDisplay =
            reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!getPlatformDisplay) {
            why = "EGL: no eglGetPlatformDisplayEXT";
            return false;
        }
        if (hasExtension(extensions, "EGL_EXT_platform_device") &&
            (hasExtension(extensions, "EGL_EXT_device_enumeration") || hasExtension(extensions, "EGL_EXT_device_base"))) {
            queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
            queryDeviceString =
                reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
        }
        return true;
    }

    // The EGL devices in the order eglQueryDevicesEXT gives them (the indices of --device).
    std::vector<EGLDeviceEXT> devices() const {
        std::vector<EGLDeviceEXT> out;
        EGLint count = 0;
        if (queryDevices && queryDevices(0, nullptr, &count) && count > 0) {
            out.resize(size_t(count));
            if (!queryDevices(count, out.data(), &count)) count = 0;
            out.resize(size_t(count));
        }
        return out;
    }

    bool isSoftware(EGLDeviceEXT dev) const {
        return hasExtension(queryDeviceString ? queryDeviceString(dev, EGL_EXTENSIONS) : nullptr,
                            "EGL_MESA_device_software");
    }

    std::string drmFile(EGLDeviceEXT dev) const {
        const char* ext = queryDeviceString ? queryDeviceString(dev, EGL_EXTENSIONS) : nullptr;
        if (!hasExtension(ext, "EGL_EXT_device_drm")) return "";
        const char* file = queryDeviceString(dev, EGL_DRM_DEVICE_FILE_EXT);
        return file ? file : "";
    }
};

std::string lowered(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

// GLFW reports errors through a callback without a user pointer; the last message is kept per
// thread so the exception can quote it.
thread_local std::string glfwLastError;
void onGlfwError(int code, const char* text) {
    glfwLastError = std::string(text ? text : "unknown") + " (GLFW error 0x" + [code] {
        char buf[16];
        std::snprintf(buf, sizeof buf, "%05X", unsigned(code));
        return std::string(buf);
    }() + ")";
}

} // namespace

struct Context::Impl {
    std::string backend, vendor, renderer, version, attempt;
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    EGLSurface surface = EGL_NO_SURFACE;
    GLFWwindow* window = nullptr;

    // Initializes `dpy` and makes a 3.3 core context current on it; on failure cleans up.
    bool tryEglDisplay(EGLDisplay dpy, std::string& why) {
        if (dpy == EGL_NO_DISPLAY) {
            why = eglErrorText("eglGetPlatformDisplayEXT");
            return false;
        }
        EGLint major = 0, minor = 0;
        if (!eglInitialize(dpy, &major, &minor)) {
            why = eglErrorText("eglInitialize");
            return false;
        }
        display = dpy;
        if (!eglBindAPI(EGL_OPENGL_API)) {
            why = eglErrorText("eglBindAPI(EGL_OPENGL_API)");
            releaseEgl();
            return false;
        }
        const char* ext = eglQueryString(dpy, EGL_EXTENSIONS);
        bool configless = hasExtension(ext, "EGL_KHR_no_config_context") ||
                          hasExtension(ext, "EGL_MESA_configless_context");
        bool surfaceless = hasExtension(ext, "EGL_KHR_surfaceless_context");
        // We render into our own FBO, so Mesa needs neither a config nor a surface. A driver without
        // either extension gets an ordinary pbuffer-capable config; one without surfaceless contexts
        // also a 1x1 pbuffer to be current on.
        EGLConfig config = EGL_NO_CONFIG_KHR;
        if (!configless || !surfaceless) {
            const EGLint want[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                   EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
            EGLint count = 0;
            if (!eglChooseConfig(dpy, want, &config, 1, &count) || count < 1) {
                why = "no EGL config for desktop OpenGL with a pbuffer";
                releaseEgl();
                return false;
            }
        }
        const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION_KHR, 3, EGL_CONTEXT_MINOR_VERSION_KHR, 3,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR, EGL_NONE};
        context = eglCreateContext(dpy, config, EGL_NO_CONTEXT, attribs);
        if (context == EGL_NO_CONTEXT) {
            why = eglErrorText("eglCreateContext(OpenGL 3.3 core)");
            releaseEgl();
            return false;
        }
        if (!surfaceless) {
            const EGLint size[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
            surface = eglCreatePbufferSurface(dpy, config, size);
            if (surface == EGL_NO_SURFACE) {
                why = eglErrorText("eglCreatePbufferSurface");
                releaseEgl();
                return false;
            }
        }
        if (!eglMakeCurrent(dpy, surface, surface, context)) {
            why = eglErrorText("eglMakeCurrent");
            releaseEgl();
            return false;
        }
        if (!checkCurrentContext(why)) {
            releaseEgl();
            return false;
        }
        return true;
    }

    void releaseEgl() {
        if (display == EGL_NO_DISPLAY) return;
        eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
        if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
        // No eglTerminate: the display is the process's one EGLDisplay for that platform (every
        // eglGetPlatformDisplay call returns the same handle), so terminating it here would pull it
        // from under any other live Context. It stays initialized until exit; a later Context's
        // eglInitialize is then a no-op. (Terminating also made Mesa dlclose swrast_dri.so with
        // two of its allocations still held, which LeakSanitizer reported as an unnamed leak.)
        display = EGL_NO_DISPLAY;
        context = EGL_NO_CONTEXT;
        surface = EGL_NO_SURFACE;
    }

    // EGL without any window system. Order: hardware EGL devices (an NVIDIA GPU server), then
    // Mesa's surfaceless platform (llvmpipe or a DRI GPU), then software EGL devices.
    bool tryEgl(std::string& report) {
        EglClient egl;
        std::string why;
        if (!egl.init(why)) {
            report += why + "; ";
            return false;
        }
        std::vector<EGLDeviceEXT> devices = egl.devices();
        auto tryDevices = [&](bool software) {
            for (size_t i = 0; i < devices.size(); ++i) {
                if (egl.isSoftware(devices[i]) != software) continue;
                std::string name = deviceName(egl, devices, i);
                if (tryEglDisplay(egl.getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), why)) {
                    attempt = name;
                    return true;
                }
                report += name + ": " + why + "; ";
            }
            return false;
        };
        if (tryDevices(false)) return true;
        if (hasExtension(egl.extensions, "EGL_MESA_platform_surfaceless")) {
            if (tryEglDisplay(egl.getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), why)) {
                attempt = "EGL surfaceless (Mesa)";
                return true;
            }
            report += "EGL surfaceless (Mesa): " + why + "; ";
        } else {
            report += "EGL: no EGL_MESA_platform_surfaceless; ";
        }
        if (tryDevices(true)) return true;
        if (devices.empty()) report += "EGL: no EGL devices; ";
        return false;
    }

    // "EGL device 1 (hardware, /dev/dri/renderD128)": the index --device and --list-devices use.
    static std::string deviceName(const EglClient& egl, const std::vector<EGLDeviceEXT>& devices, size_t i) {
        std::string drm = egl.drmFile(devices[i]);
        return "EGL device " + std::to_string(i) + " (" + (egl.isSoftware(devices[i]) ? "software" : "hardware") +
               (drm.empty() ? "" : ", " + drm) + ")";
    }

    // The one EGL device `spec` names (an index or a name, see selectEglDevice); exit 2 when it
    // names none, exit 3 when that device gives no context.
    void useEglDevice(const std::string& spec) {
        EglClient egl;
        std::string why;
        if (!egl.init(why)) core::failEnvironment("--device " + spec + ": " + why);
        std::vector<EGLDeviceEXT> devices = egl.devices();
        size_t i = selectEglDevice(spec, listEglDevices());
        if (i >= devices.size()) core::failEnvironment("--device " + spec + ": the EGL devices changed while listed");
        std::string name = deviceName(egl, devices, i);
        if (!tryEglDisplay(egl.getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), why))
            core::failEnvironment("--device " + spec + ": " + name + " gives no OpenGL 3.3 core context: " + why);
        attempt = name;
    }

    bool tryGlfw(std::string& report) {
        glfwSetErrorCallback(onGlfwError);
        glfwLastError.clear();
        if (!glfwInit()) {
            report += "GLFW: glfwInit failed: " + glfwLastError + "; ";
            return false;
        }
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE); // we render into our own FBO
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        window = glfwCreateWindow(16, 16, "shadediff", nullptr, nullptr);
        if (!window) {
            report += "GLFW: no OpenGL 3.3 core window: " + glfwLastError + "; ";
            glfwTerminate();
            return false;
        }
        glfwMakeContextCurrent(window);
        std::string why;
        if (!checkCurrentContext(why)) {
            report += "GLFW: " + why + "; ";
            releaseGlfw();
            return false;
        }
        attempt = "GLFW hidden window";
        return true;
    }

    void releaseGlfw() {
        if (!window) return;
        glfwMakeContextCurrent(nullptr);
        glfwDestroyWindow(window);
        window = nullptr;
        glfwTerminate();
    }
};

std::vector<EglDevice> listEglDevices() {
    EglClient egl;
    std::string why;
    if (!egl.init(why)) core::failEnvironment(why);
    if (!egl.queryDevices)
        core::failEnvironment("this libEGL cannot list devices (no EGL_EXT_device_enumeration and "
                              "EGL_EXT_platform_device)");
    std::vector<EGLDeviceEXT> devices = egl.devices();
    std::vector<EglDevice> out;
    for (size_t i = 0; i < devices.size(); ++i) {
        EglDevice d;
        d.index = int(i);
        d.software = egl.isSoftware(devices[i]);
        d.drmFile = egl.drmFile(devices[i]);
        Context::Impl probe;
        if (probe.tryEglDisplay(egl.getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), why)) {
            d.vendor = reinterpret_cast<const char*>(glGetString(GL_VENDOR));
            d.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
            d.version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
            probe.releaseEgl();
        } else {
            d.problem = why;
        }
        out.push_back(d);
    }
    return out;
}

size_t selectEglDevice(const std::string& spec, const std::vector<EglDevice>& devices) {
    auto listing = [&] {
        std::string s = std::to_string(devices.size()) + " EGL device" + (devices.size() == 1 ? "" : "s");
        for (const EglDevice& d : devices)
            s += (&d == &devices.front() ? ": " : ", ") + std::to_string(d.index) + " " +
                 (d.renderer.empty() ? (d.software ? "software" : "hardware") : d.renderer);
        return s + "; shadediff raster --list-devices shows them";
    };
    // Blank (empty or only spaces) names nothing: a space is part of nearly every renderer name.
    if (spec.find_first_not_of(" \t") == std::string::npos)
        core::fail("--device '" + spec + "': empty (give an index or a name; " + listing() + ")");
    bool digits = std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c); });
    if (digits) {
        if (spec.size() > 9 || size_t(std::stoul(spec)) >= devices.size())
            core::fail("--device " + spec + ": no such EGL device (" + listing() + ")");
        return size_t(std::stoul(spec));
    }
    std::vector<size_t> hits;
    const std::string want = lowered(spec);
    for (size_t i = 0; i < devices.size(); ++i) {
        const EglDevice& d = devices[i];
        if (d.drmFile == spec || (!d.renderer.empty() && lowered(d.renderer).find(want) != std::string::npos))
            hits.push_back(i);
    }
    if (hits.empty()) core::fail("--device '" + spec + "': no EGL device has that name (" + listing() + ")");
    if (hits.size() > 1)
        core::fail("--device '" + spec + "': names " + std::to_string(hits.size()) + " EGL devices; give an index (" +
                   listing() + ")");
    return hits.front();
}

Context::Context(Backend backend, const std::string& eglDevice) : impl_(std::make_unique<Impl>()) {
    if (!eglDevice.empty()) {
        if (backend == Backend::Glfw) core::fail("--device " + eglDevice + " picks an EGL device: it needs --backend egl");
        impl_->useEglDevice(eglDevice);
        impl_->backend = "egl";
        finishSetUp();
        return;
    }
    const char* display = std::getenv("DISPLAY");
    bool haveDisplay = display && *display;
    std::vector<Backend> order;
    switch (backend) {
    case Backend::Egl: order = {Backend::Egl}; break;
    case Backend::Glfw: order = {Backend::Glfw}; break;
    case Backend::Auto:
        order = haveDisplay ? std::vector{Backend::Glfw, Backend::Egl} : std::vector{Backend::Egl, Backend::Glfw};
        break;
    }
    std::string report;
    for (Backend b : order) {
        if (b == Backend::Egl && impl_->tryEgl(report)) {
            impl_->backend = "egl";
            break;
        }
        if (b == Backend::Glfw && impl_->tryGlfw(report)) {
            impl_->backend = "glfw";
            break;
        }
    }
    if (impl_->backend.empty()) {
        if (report.size() >= 2) report.resize(report.size() - 2);
        core::failEnvironment("no OpenGL 3.3 core context could be made (" + report +
                              "); for headless rendering install Mesa's EGL and DRI drivers "
                              "(apt-get install libegl-mesa0 libgl1-mesa-dri), or run under a display "
                              "(xvfb-run -a shadediff ... --backend glfw)");
    }
    finishSetUp();
}

void Context::finishSetUp() {
    detail::pinDriverModulesForSanitizers();
    impl_->vendor = reinterpret_cast<const char*>(glGetString(GL_VENDOR));
    impl_->renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    impl_->version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

Context::~Context() {
    impl_->releaseEgl();
    impl_->releaseGlfw();
}

const std::string& Context::backend() const { return impl_->backend; }
const std::string& Context::vendor() const { return impl_->vendor; }
const std::string& Context::renderer() const { return impl_->renderer; }
const std::string& Context::version() const { return impl_->version; }
const std::string& Context::attempt() const { return impl_->attempt; }

} // namespace gl
