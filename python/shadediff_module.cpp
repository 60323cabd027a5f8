// The Python module `shadediff` (docs/python.md): scenes, both renderers, the comparator and the
// exporter, called as the command line calls them; images reach numpy without a copy.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/eval.h>
#include <pybind11/stl.h>

#include <climits>
#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <utility>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "cmp/compare.h"
#include "cmp/condition.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/image.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "gl/render.h"
#include "pipeline/scene_export.h"
#include "rt/render.h"

namespace py = pybind11;

namespace {

// The exception classes, made once at import (Error, InputError, EnvironmentError).
struct ErrorClasses {
    py::object base, input, environment;
};
ErrorClasses& errorClasses() {
    static ErrorClasses* classes = new ErrorClasses(); // never destroyed: lives as long as the interpreter
    return *classes;
}

py::object jsonLoads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// A resolved scene (core::loadScene) with its `info --json` content as a dict.
struct PyScene {
    std::shared_ptr<const core::Scene> scene;
    py::object info;
};

// An image in the EXR layout (core::Image): renders, files read and arrays given.
struct PyImage {
    std::shared_ptr<core::Image> image;
};

// "color" for R G B A (and a lone Y), else the part before the dot: "specular.R" -> "specular".
std::string layerOf(const std::string& channel) {
    const auto dot = channel.find('.');
    return dot == std::string::npos ? "color" : channel.substr(0, dot);
}

std::vector<std::string> layersOf(const core::Image& img) {
    std::vector<std::string> out;
    for (const std::string& c : img.channels)
        if (out.empty() || out.back() != layerOf(c)) out.push_back(layerOf(c));
    return out;
}

// The first channel and the channel count of `layer`; exit 2 naming the layers there are.
std::pair<int, int> layerRange(const core::Image& img, const std::string& layer) {
    int first = -1, count = 0;
    for (size_t i = 0; i < img.channels.size(); ++i) {
        if (layerOf(img.channels[i]) != layer) continue;
        if (first < 0) first = int(i);
        if (int(i) != first + count) break;
        ++count;
    }
    if (first < 0) {
        std::string list;
        for (const std::string& l : layersOf(img)) list += (list.empty() ? "" : ", ") + l;
        core::fail("image has no layer '" + layer + "' (it has: " + list + ")");
    }
    return {first, count};
}

// A numpy view of `count` channels from `first`: (height, width, count), or (height, width) for a
// one-channel layer. A capsule holding the image keeps the pixels alive as long as the array.
py::array view(const PyImage& im, int first, int count, bool squeeze) {
    const core::Image& img = *im.image;
    const py::ssize_t c = py::ssize_t(img.channels.size()), f = py::ssize_t(sizeof(float));
    auto* owner = new std::shared_ptr<core::Image>(im.image);
    py::capsule base(owner, [](void* p) { delete static_cast<std::shared_ptr<core::Image>*>(p); });
    float* data = im.image->pixels.data() + first;
    const py::ssize_t h = img.height, w = img.width;
    if (squeeze && count == 1) return py::array(py::dtype::of<float>(), {h, w}, {c * w * f, c * f}, data, base);
    return py::array(py::dtype::of<float>(), {h, w, py::ssize_t(count)}, {c * w * f, c * f, f}, data, base);
}

// A numpy array (height, width[, channels]) as an image: float arrays are linear values, uint8 arrays
// 8-bit sRGB-encoded codes as a PNG holds them. Row 0 is the top row (flip glReadPixels' output).
PyImage imageFromArray(const py::array& array) {
    const bool bytes = array.dtype().is(py::dtype::of<uint8_t>());
    if (!bytes && array.dtype().kind() != 'f')
        core::fail("image array: dtype " + std::string(py::str(array.dtype())) + " (give float32/float64 linear values or uint8 sRGB codes)");
    if (array.ndim() != 2 && array.ndim() != 3)
        core::fail("image array: " + std::to_string(array.ndim()) + " dimensions (give height x width x channels)");
    const py::ssize_t h = array.shape(0), w = array.shape(1), c = array.ndim() == 3 ? array.shape(2) : 1;
    if (c != 1 && c != 3 && c != 4)
        core::fail("image array: " + std::to_string(c) + " channels (give 1, 3 or 4)");
    core::checkImageSize(w, h, "image array");
    auto img = std::make_shared<core::Image>();
    img->width = int(w);
    img->height = int(h);
    img->channels = c == 1 ? std::vector<std::string>{"Y"}
                  : c == 3 ? std::vector<std::string>{"R", "G", "B"}
                           : std::vector<std::string>{"R", "G", "B", "A"};
    img->pixels.resize(size_t(h * w * c));
    if (bytes) {
        auto a = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(array);
        for (size_t i = 0; i < img->pixels.size(); ++i) img->pixels[i] = float(a.data()[i]) / 255.0f;
        img->linear = false;
        img->bitsPerChannel = 8;
        img->format = "png";
    } else {
        auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(array);
        std::memcpy(img->pixels.data(), a.data(), img->pixels.size() * sizeof(float));
        img->format = "openexr";
    }
    return PyImage{img};
}

PyScene makeScene(core::Scene scene) {
    auto s = std::make_shared<core::Scene>(std::move(scene));
    return PyScene{s, jsonLoads(pipeline::sceneInfoJson(*s))};
}

// A path argument (str, bytes or os.PathLike) as the file system's bytes; TypeError naming the
// argument for anything else (None is never taken as a file named "None").
std::string pathArg(const py::object& path, const char* argument, const char* what) {
    if (!py::isinstance<py::str>(path) && !py::isinstance<py::bytes>(path) &&
        !py::hasattr(path, "__fspath__"))
        throw py::type_error(std::string(argument) + ": expected " + what + ", not " +
                             std::string(py::str(path.get_type().attr("__name__"))));
    return py::module_::import("os").attr("fsencode")(path).cast<std::string>();
}

// A scene argument: a Scene, or a path to load.
std::shared_ptr<const core::Scene> sceneArg(const py::object& scene) {
    if (py::isinstance<PyScene>(scene)) return scene.cast<const PyScene&>().scene;
    const std::string path = pathArg(scene, "scene", "a Scene or a path (str, bytes, os.PathLike)");
    return std::make_shared<core::Scene>(core::loadScene(path));
}

// An integer argument (int, or anything with __index__ such as numpy's integers); TypeError naming
// the argument for anything else, bool included (True is not 1 sample). The value's range is the
// caller's check (core/limits.h); one too big for 64 bits is kept at the 64-bit limit, which every
// check refuses with the argument's name.
long long intArg(const py::handle& value, const char* argument) {
    if (PyBool_Check(value.ptr()) || !PyIndex_Check(value.ptr()) ||
        py::isinstance(value, py::module_::import("numpy").attr("bool_")))
        throw py::type_error(std::string(argument) + ": expected an int, not " +
                             std::string(py::str(value.get_type().attr("__name__"))));
    py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr()));
    if (!i) throw py::error_already_set();
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
    return overflow > 0 ? LLONG_MAX : overflow < 0 ? LLONG_MIN : v;
}

// An optional image side (None: the scene's), checked as `--width`/`--height` are.
std::optional<int> sideArg(const py::object& value, const char* argument) {
    if (value.is_none()) return std::nullopt;
    const long long v = intArg(value, argument);
    core::checkImageSide(v, argument);
    return int(v);
}

// A condition or metric list: one string or a list of strings.
std::vector<std::string> stringsArg(const py::object& value, const char* argument) {
    if (value.is_none()) return {};
    if (py::isinstance<py::str>(value)) return {value.cast<std::string>()};
    try {
        return value.cast<std::vector<std::string>>();
    } catch (const py::cast_error&) {
        throw py::type_error(std::string(argument) + ": expected a string or a list of strings, not " +
                             std::string(py::str(value.get_type().attr("__name__"))));
    }
}

// Runs `work` on a thread of its own while this thread, with the GIL, checks for signals every
// 50 ms: Ctrl-C sets `cancel` (the work stops where it can) and raises KeyboardInterrupt.
void interruptible(const std::function<void()>& work, std::atomic<bool>* cancel = nullptr) {
    std::mutex m;
    std::condition_variable cv;
    bool done = false, interrupted = false;
    std::exception_ptr error;
    std::thread worker([&] {
        try {
            work();
        } catch (...) {
            error = std::current_exception();
        }
        std::lock_guard<std::mutex> lock(m);
        done = true;
        cv.notify_all();
    });
    {
        py::gil_scoped_release unlocked;
        std::unique_lock<std::mutex> lock(m);
        while (!done) {
            if (cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) break;
            if (interrupted) continue;
            lock.unlock();
            {
                py::gil_scoped_acquire locked;
                if (PyErr_CheckSignals() != 0) {
                    interrupted = true;
                    if (cancel) *cancel = true;
                }
            }
            lock.lock();
        }
    }
    worker.join();
    if (interrupted) throw py::error_already_set(); // the KeyboardInterrupt (or what the handler raised)
    if (error) std::rethrow_exception(error);
}

// An image argument: an Image, a numpy array, or a path to read.
std::shared_ptr<core::Image> imageArg(const py::object& image, std::string& name) {
    if (py::isinstance<PyImage>(image)) {
        name = "<image>";
        return image.cast<const PyImage&>().image;
    }
    if (py::isinstance<py::array>(image)) {
        name = "<array>";
        return imageFromArray(image.cast<py::array>()).image;
    }
    if (!py::isinstance<py::str>(image) && !py::isinstance<py::bytes>(image) && !py::hasattr(image, "__fspath__"))
        throw py::type_error("expected an Image, a numpy array or a path (str, bytes, os.PathLike), not " +
                             std::string(py::str(image.get_type().attr("__name__"))));
    name = py::module_::import("os").attr("fsdecode")(image).cast<std::string>();
    std::filesystem::path file = pathArg(image, "image", "a path");
    py::gil_scoped_release unlocked;
    return std::make_shared<core::Image>(core::readImage(file));
}

// The scene at the size asked for (a copy only when the size changes).
std::shared_ptr<const core::Scene> sized(std::shared_ptr<const core::Scene> s, const py::object& widthArg,
                                         const py::object& heightArg) {
    const std::optional<int> width = sideArg(widthArg, "width"), height = sideArg(heightArg, "height");
    if (!width && !height) return s;
    auto copy = std::make_shared<core::Scene>(*s);
    core::setImageSize(*copy, width.value_or(s->width), height.value_or(s->height));
    return copy;
}

PyImage frameImage(const core::Frame& frame) { return PyImage{std::make_shared<core::Image>(core::frameAllLayers(frame))}; }

// A 4x4 glm matrix as a numpy array indexed [row, column] (the mathematical layout).
py::array_t<float> matrixArray(const glm::mat4& m) {
    py::array_t<float> a({4, 4});
    auto r = a.mutable_unchecked<2>();
    for (int row = 0; row < 4; ++row)
        for (int col = 0; col < 4; ++col) r(row, col) = m[col][row];
    return a;
}

PyImage ray(const py::object& sceneObj, const std::string& shading, const py::object& sppArg,
            const py::object& width, const py::object& height, bool shadows, const std::string& lod,
            const py::object& threadsArg) {
    rt::RenderOptions options;
    options.shading = core::parseShadingMode(shading);
    const long long spp = intArg(sppArg, "spp");
    core::checkSpp(spp, "spp");
    options.spp = int(spp);
    options.shadows = shadows;
    if (lod != "analytic" && lod != "quad") core::fail("lod '" + lod + "': must be analytic or quad");
    options.lod = lod == "quad" ? rt::Lod::Quad : rt::Lod::Analytic;
    const long long threads = intArg(threadsArg, "threads");
    core::checkThreads(threads, "threads");
    options.threads = int(std::min<long long>(threads, INT_MAX)); // more than the machine has: all
    options.progress = false;
    auto scene = sized(sceneArg(sceneObj), width, height);
    std::atomic<bool> cancel{false};
    options.cancel = &cancel;
    core::Frame frame;
    interruptible([&] { frame = rt::render(*scene, options); }, &cancel);
    return frameImage(frame);
}

PyImage raster(const py::object& sceneObj, const std::string& shading, const py::object& width,
               const py::object& height, const py::object& msaaArg, const std::string& backend, const std::string& device,
               const std::optional<std::string>& shader) {
    gl::RenderOptions options;
    options.shading = core::parseShadingMode(shading);
    if (options.shading == core::ShadingMode::Exact)
        core::fail("shading 'exact' is ray-only; raster takes phong, gouraud or flat");
    options.backend = gl::parseBackend(backend, "backend");
    options.device = device;
    const long long msaa = intArg(msaaArg, "msaa");
    core::checkMsaa(msaa, "msaa");
    options.msaa = int(msaa);
    if (shader) {
        options.shaderFile = *shader;
        options.shaderSource = core::readInputFile(*shader, "shader file");
    }
    auto scene = sized(sceneArg(sceneObj), width, height);
    // On a thread of its own: its GL context is never current on the caller's thread, so a caller
    // drawing with PyOpenGL keeps its own context current. Ctrl-C is raised when the frame is done.
    core::Frame frame;
    interruptible([&] { frame = gl::render(*scene, options); });
    return frameImage(frame);
}

py::dict compare(const py::object& refObj, const py::object& testObj, const std::string& mask,
                 const py::object& failOnArg, const py::object& warnOnArg,
                 const py::object& metricsArg, const std::string& layer,
                 const py::object& maskImage, double exposure, const std::string& tonemapper,
                 const std::string& hdr, double highlightThreshold, bool maps) {
    const std::vector<std::string> failOn = stringsArg(failOnArg, "fail_on"), warnOn = stringsArg(warnOnArg, "warn_on");
    std::optional<std::string> metrics;
    for (const std::string& name : stringsArg(metricsArg, "metrics")) metrics = metrics ? *metrics + "," + name : name;
    cmp::CompareOptions options;
    if (metrics) options.metrics = cmp::parseMetricList(*metrics);
    options.mask = cmp::parseMaskMode(mask);
    options.layer = layer == "color" || layer == "total" ? "" : layer;
    options.analysis.threshold = highlightThreshold;
    options.heatmapMetric = metrics ? options.metrics.front() : cmp::Metric::Flip;
    options.keepMaps = maps;
    options.exposure = exposure;
    options.tonemapper = cmp::parseTonemapper(tonemapper);
    options.hdr = cmp::parseHdr(hdr, "hdr");
    std::vector<cmp::Condition> conditions;
    for (const std::string& e : failOn) conditions.push_back(cmp::parseCondition(e, true, "fail_on"));
    for (const std::string& e : warnOn) conditions.push_back(cmp::parseCondition(e, false, "warn_on"));
    // The checks `compare` makes, with this function's argument names.
    cmp::checkSingleComparisonConditions(conditions, options.hdr, "fail_on", "warn_on", "hdr='off'");
    cmp::checkHighlightThreshold(highlightThreshold, "highlight_threshold");
    cmp::checkExposure(exposure, "exposure");
    if (!maskImage.is_none()) {
        std::string name;
        auto m = imageArg(maskImage, name);
        options.maskImage = cmp::maskFromImage(*m);
        options.maskImageWidth = m->width;
        options.maskImageHeight = m->height;
        options.maskImageName = name;
    }
    std::string refName, testName;
    auto ref = imageArg(refObj, refName);
    auto test = imageArg(testObj, testName);
    cmp::Report report;
    cmp::Judgement judgement;
    std::string json;
    interruptible([&] {
        report = cmp::compareImages(*ref, *test, refName, testName, options);
        judgement = cmp::judge(report, conditions);
        json = cmp::toJson(report, &judgement);
    });
    py::dict out = jsonLoads(json);
    if (maps) {
        py::dict m;
        auto plane = [](std::vector<float> v, int w, int h) {
            auto* owner = new std::vector<float>(std::move(v));
            py::capsule base(owner, [](void* p) { delete static_cast<std::vector<float>*>(p); });
            return py::array(py::dtype::of<float>(), {py::ssize_t(h), py::ssize_t(w)}, owner->data(), base);
        };
        if (!report.errorMap.empty()) m["error"] = plane(std::move(report.errorMap), report.width, report.height);
        if (report.specular) m["specular_lost"] = plane(std::move(report.specular->lostEnergy), report.width, report.height);
        if (report.diffuse) m["diffuse_lost"] = plane(std::move(report.diffuse->lostEnergy), report.width, report.height);
        out["maps"] = m;
    }
    return out;
}

} // namespace

PYBIND11_MODULE(shadediff, m) {
    m.doc() = "shadediff: the Embree reference, the OpenGL rasterizer and the comparator (docs/python.md)";
    // numpy and pybind11's view of it are set up here, once, under the import's lock: set up lazily,
    // by the first call that returns an array, two threads calling at once deadlocked.
    py::module_::import("numpy");
    (void)py::dtype::of<float>();

    // The exception classes: str(e) is the one-line message, e.exit_code the command line's exit code.
    py::dict ns;
    py::exec(R"(
class Error(Exception):
    """A shadediff error: str(e) is the message, exit_code the command line's exit code."""
    exit_code = 1
class InputError(Error):
    """Bad input or usage (exit code 2)."""
    exit_code = 2
class EnvironmentError(Error):
    """An environment problem: no GL context, an output folder not writable (exit code 3)."""
    exit_code = 3
)", ns);
    for (const char* name : {"Error", "InputError", "EnvironmentError"}) {
        ns[name].attr("__module__") = "shadediff";
        m.attr(name) = ns[name];
    }
    errorClasses() = {ns["Error"], ns["InputError"], ns["EnvironmentError"]};
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const core::Error& e) {
            const ErrorClasses& c = errorClasses();
            const py::object& cls = e.exitCode() == core::kExitBadInput      ? c.input
                                  : e.exitCode() == core::kExitEnvironment ? c.environment
                                                                           : c.base;
            // Our messages may quote bytes that are not UTF-8 (a file's content or name): escaped,
            // never an empty message.
            const std::string what = e.what();
            py::object message = py::reinterpret_steal<py::object>(
                PyUnicode_DecodeUTF8(what.data(), py::ssize_t(what.size()), "backslashreplace"));
            PyErr_SetObject(cls.ptr(), message.ptr());
        }
    });

    py::class_<PyScene>(m, "Scene", "A resolved scene; scene['camera'] etc. as `shadediff info --json` gives them")
        .def_property_readonly("info", [](const PyScene& s) { return s.info; }, "the whole `info --json` document as a dict")
        .def("__getitem__", [](const PyScene& s, const std::string& key) { return s.info[py::str(key)]; })
        .def("__contains__", [](const PyScene& s, const std::string& key) { return s.info.contains(py::str(key)); })
        .def("keys", [](const PyScene& s) { return s.info.attr("keys")(); })
        .def_property_readonly("width", [](const PyScene& s) { return s.scene->width; })
        .def_property_readonly("height", [](const PyScene& s) { return s.scene->height; })
        .def_property_readonly("file", [](const PyScene& s) { return s.scene->file.string(); })
        .def_property_readonly("view", [](const PyScene& s) { return matrixArray(s.scene->camera.viewFromWorld()); },
                               "view_from_world as a 4x4 float32 array indexed [row, column]")
        .def_property_readonly("projection", [](const PyScene& s) {
                return matrixArray(s.scene->camera.clipFromView(float(s.scene->width) / float(s.scene->height)));
            }, "clip_from_view (GL's perspective) at the scene's aspect, indexed [row, column]")
        .def("resized", [](const PyScene& s, const py::object& width, const py::object& height) {
                core::Scene copy = *s.scene;
                const long long w = intArg(width, "width"), h = intArg(height, "height");
                core::checkImageSide(w, "width");
                core::checkImageSide(h, "height");
                core::setImageSize(copy, int(w), int(h));
                return makeScene(std::move(copy));
            }, py::arg("width"), py::arg("height"), "the same scene at another image size")
        .def("__repr__", [](const PyScene& s) {
            return "<shadediff.Scene " + s.scene->file.string() + " " + std::to_string(s.scene->width) + "x" +
                   std::to_string(s.scene->height) + ">";
        });

    py::class_<PyImage>(m, "Image", "An image in the EXR layout: every layer of a render, a file read, or an array")
        .def_property_readonly("width", [](const PyImage& i) { return i.image->width; })
        .def_property_readonly("height", [](const PyImage& i) { return i.image->height; })
        .def_property_readonly("channels", [](const PyImage& i) { return i.image->channels; })
        .def_property_readonly("layers", [](const PyImage& i) { return layersOf(*i.image); })
        .def_property_readonly("linear", [](const PyImage& i) { return i.image->linear; })
        .def_property_readonly("pixels", [](const PyImage& i) {
                return view(i, 0, int(i.image->channels.size()), false);
            }, "every channel: float32 (height, width, channels), row 0 at the top, no copy")
        .def("__getitem__", [](const PyImage& i, const std::string& layer) {
                auto [first, count] = layerRange(*i.image, layer);
                return view(i, first, count, true);
            }, "one layer as a float32 view: 'color' (h, w, 4), 'specular' (h, w, 3), 'depth' (h, w), ...")
        .def("__contains__", [](const PyImage& i, const std::string& layer) {
            auto l = layersOf(*i.image);
            return std::find(l.begin(), l.end(), layer) != l.end();
        })
        .def("__repr__", [](const PyImage& i) {
            std::string layers;
            for (const std::string& l : layersOf(*i.image)) layers += (layers.empty() ? "" : " ") + l;
            return "<shadediff.Image " + std::to_string(i.image->width) + "x" + std::to_string(i.image->height) +
                   " " + layers + ">";
        });

    m.def("load_scene", [](const py::object& path) {
            return makeScene(core::loadScene(pathArg(path, "path", "a path (str, bytes, os.PathLike)")));
        }, py::arg("path"),
          "Loads and validates a scene file (InputError with the loader's message on bad input).");
    m.def("read_image", [](const py::object& path) {
            std::string name;
            pathArg(path, "path", "a path (str, bytes, os.PathLike)");
            return PyImage{imageArg(path, name)};
        }, py::arg("path"), "Reads any image OpenImageIO reads (an EXR keeps every layer).");
    m.def("image", &imageFromArray, py::arg("array"),
          "An Image from a numpy array (h, w[, 1|3|4]): floats are linear, uint8 sRGB codes; row 0 on top.");
    m.def("ray", &ray, py::arg("scene"), py::kw_only(), py::arg("shading") = "exact", py::arg("spp") = 1,
          py::arg("width") = py::none(), py::arg("height") = py::none(), py::arg("shadows") = false,
          py::arg("lod") = "analytic", py::arg("threads") = 0,
          "The Embree reference render, every AOV (as `shadediff ray`).");
    m.def("raster", &raster, py::arg("scene"), py::kw_only(), py::arg("shading") = "phong",
          py::arg("width") = py::none(), py::arg("height") = py::none(), py::arg("msaa") = 1,
          py::arg("backend") = "egl", py::arg("device") = "", py::arg("shader") = py::none(),
          "The OpenGL rasterizer, every AOV (as `shadediff raster`; headless EGL by default).");
    m.def("compare", &compare, py::arg("ref"), py::arg("test"), py::kw_only(), py::arg("mask") = "all",
          py::arg("fail_on") = py::none(), py::arg("warn_on") = py::none(),
          py::arg("metrics") = py::none(), py::arg("layer") = "", py::arg("mask_image") = py::none(),
          py::arg("exposure") = 0.0, py::arg("tonemapper") = "aces", py::arg("hdr") = "auto",
          py::arg("highlight_threshold") = 0.1, py::arg("maps") = true,
          "The report of `shadediff compare --json` as a dict, with the per-pixel maps under 'maps'.");
    m.def("export", [](const py::object& scene, const py::object& path) {
            auto s = sceneArg(scene);
            const std::string file = pathArg(path, "path", "a path (str, bytes, os.PathLike)");
            py::gil_scoped_release unlocked;
            pipeline::exportScene(*s, file);
        }, py::arg("scene"), py::arg("path"), "Writes the scene's triangles as .obj, .gltf or .glb (as `shadediff export`).");
}
