#pragma once
// An OpenGL 3.3 core context made current on the calling thread: headless through EGL (Mesa's
// surfaceless platform, or an EGL device such as an NVIDIA GPU) or on a hidden GLFW window.
#include <memory>
#include <string>

#include "gl/render.h"

namespace gl {

class Context {
  public:
    // Makes a context current. Auto: EGL when DISPLAY is unset, GLFW otherwise, falling back to
    // the other. Throws core::Error (exit 3) naming every attempt and how to get GL.
    explicit Context(Backend backend);
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    const std::string& backend() const;  // "egl" or "glfw"
    const std::string& renderer() const; // GL_RENDERER
    const std::string& version() const;  // GL_VERSION
    const std::string& attempt() const;  // which EGL platform/device or GLFW, in words

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gl
