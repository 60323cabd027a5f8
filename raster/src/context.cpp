// GL 3.3 core contexts without a window system (EGL) or on a hidden GLFW window.
// libepoxy's GL header must come before the EGL and GLFW headers (it replaces the GL prototypes).
#include <epoxy/gl.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "gl/context.h"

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
    std::string backend, renderer, version, attempt;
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
        // Mesa needs neither a config nor a surface: we render into our own FBO. Drivers without
        // those extensions get an ordinary config and a 1x1 pbuffer to be current on.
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
        const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!client) {
            report += "EGL: no client extensions (libEGL without EGL_EXT_client_extensions); ";
            return false;
        }
        // Through eglGetProcAddress, not libepoxy: epoxy's eglGetPlatformDisplay wrapper aborts
        // when no display exists yet.
        auto getPlatformDisplay =
            reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!getPlatformDisplay) {
            report += "EGL: no eglGetPlatformDisplayEXT; ";
            return false;
        }
        std::vector<EGLDeviceEXT> hardware, software;
        if (hasExtension(client, "EGL_EXT_platform_device") &&
            (hasExtension(client, "EGL_EXT_device_enumeration") || hasExtension(client, "EGL_EXT_device_base"))) {
            auto queryDevices =
                reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
            auto queryDeviceString =
                reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
            EGLint count = 0;
            if (queryDevices && queryDevices(0, nullptr, &count) && count > 0) {
                std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
                queryDevices(count, devices.data(), &count);
                devices.resize(size_t(count));
                for (EGLDeviceEXT dev : devices) {
                    const char* ext = queryDeviceString ? queryDeviceString(dev, EGL_EXTENSIONS) : nullptr;
                    (hasExtension(ext, "EGL_MESA_device_software") ? software : hardware).push_back(dev);
                }
            }
        }
        auto tryDevices = [&](const std::vector<EGLDeviceEXT>& devices, const char* kind) {
            for (size_t i = 0; i < devices.size(); ++i) {
                std::string why;
                std::string name = std::string("EGL ") + kind + " device " + std::to_string(i);
                if (tryEglDisplay(getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), why)) {
                    attempt = name;
                    return true;
                }
                report += name + ": " + why + "; ";
            }
            return false;
        };
        if (tryDevices(hardware, "hardware")) return true;
        if (hasExtension(client, "EGL_MESA_platform_surfaceless")) {
            std::string why;
            if (tryEglDisplay(getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), why)) {
                attempt = "EGL surfaceless (Mesa)";
                return true;
            }
            report += "EGL surfaceless (Mesa): " + why + "; ";
        } else {
            report += "EGL: no EGL_MESA_platform_surfaceless; ";
        }
        if (tryDevices(software, "software")) return true;
        if (hardware.empty() && software.empty()) report += "EGL: no EGL devices; ";
        return false;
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

Context::Context(Backend backend) : impl_(std::make_unique<Impl>()) {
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
    detail::pinDriverModulesForSanitizers();
    impl_->renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    impl_->version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

Context::~Context() {
    impl_->releaseEgl();
    impl_->releaseGlfw();
}

const std::string& Context::backend() const { return impl_->backend; }
const std::string& Context::renderer() const { return impl_->renderer; }
const std::string& Context::version() const { return impl_->version; }
const std::string& Context::attempt() const { return impl_->attempt; }

} // namespace gl
