"""A headless OpenGL 3.3 core context (PyOpenGL through EGL, Mesa's surfaceless platform) and a
float framebuffer to draw into: what the examples share. Set PYOPENGL_PLATFORM=egl before importing
OpenGL (this module does it when it is imported first)."""
import ctypes
import os

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("EGL_PLATFORM", "surfaceless")

import numpy as np  # noqa: E402
from OpenGL import EGL  # noqa: E402
from OpenGL import GL as gl  # noqa: E402


class Context:
    """An EGL context made current on this thread, with a GL_RGBA32F colour target and a depth
    buffer of width x height bound for drawing."""

    def __init__(self, width, height):
        self.width, self.height = width, height
        self.display = EGL.eglGetDisplay(EGL.EGL_DEFAULT_DISPLAY)
        major, minor = EGL.EGLint(), EGL.EGLint()
        if not EGL.eglInitialize(self.display, ctypes.pointer(major), ctypes.pointer(minor)):
            raise RuntimeError("eglInitialize failed: is EGL_PLATFORM=surfaceless set and Mesa's libEGL installed?")
        EGL.eglBindAPI(EGL.EGL_OPENGL_API)
        attributes = (EGL.EGLint * 7)(EGL.EGL_CONTEXT_MAJOR_VERSION, 3, EGL.EGL_CONTEXT_MINOR_VERSION, 3,
                                      EGL.EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL.EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL.EGL_NONE)
        self.context = EGL.eglCreateContext(self.display, EGL.EGLConfig(),  # EGL_NO_CONFIG_KHR
                                             EGL.EGL_NO_CONTEXT, attributes)
        if not self.context:
            raise RuntimeError("eglCreateContext: no OpenGL 3.3 core context")
        EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, self.context)
        self.fbo = gl.glGenFramebuffers(1)
        gl.glBindFramebuffer(gl.GL_FRAMEBUFFER, self.fbo)
        color, depth = gl.glGenRenderbuffers(2)
        gl.glBindRenderbuffer(gl.GL_RENDERBUFFER, color)
        gl.glRenderbufferStorage(gl.GL_RENDERBUFFER, gl.GL_RGBA32F, width, height)
        gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, gl.GL_COLOR_ATTACHMENT0, gl.GL_RENDERBUFFER, color)
        gl.glBindRenderbuffer(gl.GL_RENDERBUFFER, depth)
        gl.glRenderbufferStorage(gl.GL_RENDERBUFFER, gl.GL_DEPTH_COMPONENT24, width, height)
        gl.glFramebufferRenderbuffer(gl.GL_FRAMEBUFFER, gl.GL_DEPTH_ATTACHMENT, gl.GL_RENDERBUFFER, depth)
        if gl.glCheckFramebufferStatus(gl.GL_FRAMEBUFFER) != gl.GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError("the float framebuffer is incomplete")
        gl.glViewport(0, 0, width, height)

    def read(self):
        """The colour target as float32 (height, width, 4), row 0 at the TOP (glReadPixels gives the
        bottom row first)."""
        gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
        data = gl.glReadPixels(0, 0, self.width, self.height, gl.GL_RGBA, gl.GL_FLOAT)
        return np.flipud(np.frombuffer(data, np.float32).reshape(self.height, self.width, 4)).copy()

    def close(self):
        EGL.eglMakeCurrent(self.display, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, EGL.EGL_NO_CONTEXT)
        EGL.eglDestroyContext(self.display, self.context)


def program(vertex_source, fragment_source):
    """Compiles and links a GL program; raises with the driver's log on failure."""
    def stage(kind, source):
        s = gl.glCreateShader(kind)
        gl.glShaderSource(s, source)
        gl.glCompileShader(s)
        if not gl.glGetShaderiv(s, gl.GL_COMPILE_STATUS):
            raise RuntimeError(gl.glGetShaderInfoLog(s).decode())
        return s
    p = gl.glCreateProgram()
    gl.glAttachShader(p, stage(gl.GL_VERTEX_SHADER, vertex_source))
    gl.glAttachShader(p, stage(gl.GL_FRAGMENT_SHADER, fragment_source))
    gl.glLinkProgram(p)
    if not gl.glGetProgramiv(p, gl.GL_LINK_STATUS):
        raise RuntimeError(gl.glGetProgramInfoLog(p).decode())
    return p
