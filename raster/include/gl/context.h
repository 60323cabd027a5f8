#pragma once
// An OpenGL 3.3 core context made current on the calling thread: headless through EGL (Mesa's
// surfaceless platform, or an EGL device such as an NVIDIA GPU) or on a hidden GLFW window.
#include <memory>
#include <string>
#include <vector>

#include "gl/render.h"

namespace gl {

// One EGL device (EGL_EXT_device_enumeration), as `raster --list-devices` shows it.
struct EglDevice {
    int index = 0;         // what --device takes: the order eglQueryDevicesEXT gives
    bool software = false; // EGL_MESA_device_software (Mesa's llvmpipe/softpipe)
    std::string drmFile;   // EGL_DRM_DEVICE_FILE_EXT, "" without EGL_EXT_device_drm
    std::string vendor, renderer, version; // of a 3.3 core context on it ("" when none)
    std::string problem;   // why no context could be made on it
};

// Every EGL device, each probed with a 3.3 core context. Throws core::Error (exit 3) when libEGL
// cannot enumerate devices.
std::vector<EglDevice> listEglDevices();

// The position in `devices` that `spec` names: a decimal index, the DRM device file, or a
// case-insensitive part of one device's GL_RENDERER. Throws core::Error (exit 2, one line that
// lists the devices) when it names none or several.
size_t selectEglDevice(const std::string& spec, const std::vector<EglDevice>& devices);

class Context {
  public:
    // Makes a context current. Auto: EGL when DISPLAY is unset, GLFW otherwise, falling back to
    // the other. Throws core::Error (exit 3) naming every attempt and how to get GL.
    // A non-empty `eglDevice` (see selectEglDevice) uses that EGL device and nothing else: exit 2
    // when it names no device or backend is Glfw, exit 3 when the device gives no context.
    explicit Context(Backend backend, const std::string& eglDevice = "");
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    const std::string& backend() const;  // "egl" or "glfw"
    const std::string& vendor() const;   // GL_VENDOR
    const std::string& renderer() const; // GL_RENDERER
    const std::string& version() const;  // GL_VERSION
    const std::string& attempt() const;  // which EGL platform/device or GLFW, in words

  private:
    void finishSetUp();
    struct Impl;
    friend std::vector<EglDevice> listEglDevices();
    std::unique_ptr<Impl> impl_;
};

} // namespace gl
