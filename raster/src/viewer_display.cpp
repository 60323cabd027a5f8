// The viewer's lost display: an Xlib IO error handler that ends the run with exit 3 (kept apart
// from viewer.cpp: Xlib's header defines macros such as None and Bool).
#include "viewer_display.h"

#include <X11/Xlib.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/error.h"
#include "core/output_file.h"

namespace gl::detail {
namespace {

// The display going away (the X server killed, the connection broken) ends the run with one line
// and exit 3. Xlib calls this from inside whichever call found the connection gone; it must not
// return (Xlib would exit 1 with its own lines), so it writes the line prepared at start-up,
// removes the temporaries of a write in progress and _exits. Only async-signal-safe calls.
char displayLostLine[256];
int onDisplayLost(Display*) {
    ssize_t ignored = ::write(STDERR_FILENO, displayLostLine, std::strlen(displayLostLine));
    (void)ignored;
    core::removeRememberedTemporaries();
    ::_exit(core::kExitEnvironment);
}

} // namespace

void catchDisplayLoss() {
    const char* name = std::getenv("DISPLAY");
    std::snprintf(displayLostLine, sizeof displayLostLine,
                  "shadediff: error: view on display %.160s: the display went away\n", name ? name : "(unset)");
    XSetIOErrorHandler(onDisplayLost);
}

} // namespace gl::detail
