#pragma once
// The viewer's X display going away mid-run: one line and exit 3 instead of Xlib's exit 1.

namespace gl::detail {

// From now on, a lost connection to the X display (the server killed, the socket broken) prints
// "shadediff: error: view on display NAME: the display went away", removes the temporaries of a
// write in progress (core::rememberTemporary) and ends the process with exit 3. Call after
// glfwInit, on the thread that runs the window.
void catchDisplayLoss();

} // namespace gl::detail
