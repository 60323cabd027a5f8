#pragma once
// The viewer's live reference: a background thread that renders the latest requested view with the
// ray caster (handed in by the command line), a coarse image first, then full resolution. The
// window thread never waits for it: request() and take() only hold a mutex for a copy.
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "core/scene.h"

namespace gl::detail {

// Renders `scene` at its width x height in `mode` (linear, row 0 at the top; color and specular used).
using ReferenceRenderer = std::function<core::Frame(const core::Scene& scene, core::ShadingMode mode)>;

// What the reference shows: the view and the settings that change its pixels.
struct ReferenceView {
    core::Camera camera;
    core::SpecularModel specularModel = core::SpecularModel::Phong;
    core::ShadingMode mode = core::ShadingMode::Exact;
    int width = 0, height = 0; // full resolution
    int sceneVersion = 0;      // the viewer's count of changes to materials and lights
};
bool sameView(const ReferenceView& a, const ReferenceView& b);

struct ReferenceImage {
    uint64_t generation = 0; // of the request it answers (1, 2, ...)
    bool full = false;       // false: the coarse image (a quarter of the width and height)
    int width = 0, height = 0;
    std::vector<glm::vec4> color; // linear RGB, row 0 at the top
    std::vector<glm::vec3> specular; // the specular layer, the same layout
    double seconds = 0;      // the ray caster's time for this image
    std::string error;       // non-empty: the render failed with this message (no pixels)
};

// A coarse image is this many times smaller in each direction than the full one.
constexpr int kCoarseFactor = 4;

class ReferenceWorker {
  public:
    ReferenceWorker(const core::Scene& scene, ReferenceRenderer render);
    ~ReferenceWorker(); // stops after the image in progress
    ReferenceWorker(const ReferenceWorker&) = delete;
    ReferenceWorker& operator=(const ReferenceWorker&) = delete;
    // Asks for `view` (the newest request replaces one not started); returns its generation.
    uint64_t request(const ReferenceView& view);
    // The scene later requests render (materials or lights changed); the image in progress keeps its own.
    void setScene(const core::Scene& scene);
    // Moves the newest finished image into `out` when there is one not taken yet.
    bool take(ReferenceImage& out);
    // True while an image is being rendered or a request waits.
    bool busy();

  private:
    void run();
    core::Scene scene_;
    ReferenceRenderer render_;
    std::mutex mutex_;
    std::condition_variable wake_;
    ReferenceView wanted_;
    uint64_t wantedGeneration_ = 0, startedGeneration_ = 0;
    bool working_ = false, stop_ = false, haveResult_ = false;
    ReferenceImage result_;
    std::thread thread_; // last: started when everything above is ready
};

} // namespace gl::detail
