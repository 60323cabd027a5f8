"""A headless OpenGL 3.3 core context (PyOpenGL through EGL, Mesa's surfaceless platform) and a
float framebuffer to draw into: what the examples share. Set PYOPENGL_PLATFORM=egl before importing
OpenGL (this module does it when it is imported first). `main(program)` runs an example's main
with the project's exit codes: bad input one line and exit 2, no GL context one line and exit 3."""
import ctypes
import os
import sys

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("EGL_PLATFORM", "surfaceless")

import numpy as np  # noqa: E402
from OpenGL import GL as gl  # noqa: E402

try:
    from OpenGL import EGL  # noqa: E402
except Exception as e:  # reported when a context is asked for, with exit 3
    EGL, EGL_PROBLEM = None, e


class NoContext(RuntimeError):
    """No headless OpenGL 3.3 context here: an environment problem (exit 3)."""


def main(program):
    """Runs `program()` and exits with its code; shadediff errors and a missing GL context are one
    line on stderr with their exit code (2 bad input, 3 environment), not a traceback."""
    import shadediff
    name = os.path.basename(sys.argv[0])
    try:
        code = program()
    except shadediff.Error as e:
        print(f"{name}: {e}", file=sys.stderr)
        code = e.exit_code
    except NoContext as e:
        print(f"{name}: {e}", file=sys.stderr)
        code = 3
    sys.exit(code)


class Context:
    """An EGL context made current on this thread, with a GL_RGBA32F colour target and a depth
    buffer of width x height bound for drawing."""

    def __init__(self, width, height):
        try:
            self._open(width, height)
        except NoContext:
            raise
        except Exception as e:  # PyOpenGL's own errors when EGL or Mesa is missing or broken
            op = getattr(getattr(e, "baseOperation", None), "__name__", None)
            what = f"{type(e).__name__} {getattr(e, 'err', '')} from {op}" if op else str(e).splitlines()[0]
            raise NoContext(f"no headless OpenGL 3.3 context (EGL): {what}") from None

    def _open(self, width, height):
        if EGL is None:
            raise NoContext(f"no headless OpenGL 3.3 context: PyOpenGL's EGL does not load ({EGL_PROBLEM})")
        self.width, self.height = width, height
        self.display = EGL.eglGetDisplay(EGL.EGL_DEFAULT_DISPLAY)
        major, minor = EGL.EGLint(), EGL.EGLint()
        if not EGL.eglInitialize(self.display, ctypes.pointer(major), ctypes.pointer(minor)):
            raise NoContext("eglInitialize failed: is EGL_PLATFORM=surfaceless set and Mesa's libEGL installed?")
        EGL.eglBindAPI(EGL.EGL_OPENGL_API)
        attributes = (EGL.EGLint * 7)(EGL.EGL_CONTEXT_MAJOR_VERSION, 3, EGL.EGL_CONTEXT_MINOR_VERSION, 3,
                                      EGL.EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL.EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL.EGL_NONE)
        self.context = EGL.eglCreateContext(self.display, EGL.EGLConfig(),  # EGL_NO_CONFIG_KHR
                                             EGL.EGL_NO_CONTEXT, attributes)
        if not self.context:
            raise NoContext("eglCreateContext: no OpenGL 3.3 core context")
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
            raise NoContext("the float framebuffer is incomplete")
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
