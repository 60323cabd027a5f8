#pragma once
// OpenImageIO keeps errors (per object, and per thread globally) until someone reads them, and
// otherwise prints them on stderr when the ImageInput/ImageOutput dies or the program exits. The
// image and texture readers read them here, so a failure is one line, ours.
#include <algorithm>
#include <string>

#include <OpenImageIO/imageio.h>

namespace core {

// The pending error of `io` (or, if it has none, the global one) on one line; "unknown error"
// when there is none. Clears both.
template <class T> std::string takeOiioError(const T* io) {
    std::string msg = io ? io->geterror() : std::string();
    std::string global = OIIO::geterror();
    if (msg.empty()) msg = global;
    std::replace(msg.begin(), msg.end(), '\n', ' '); // OIIO messages may span lines
    while (!msg.empty() && msg.back() == ' ')
        msg.pop_back();
    return msg.empty() ? std::string("unknown error") : msg;
}

} // namespace core
