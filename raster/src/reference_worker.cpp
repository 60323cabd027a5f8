// The live reference's thread: takes the newest request, renders it coarse and then full (skipping
// the full image when a newer request came in meanwhile), and leaves each image for the window.
#include "reference_worker.h"

#include <algorithm>
#include <chrono>
#include <exception>

#include "core/error.h"

namespace gl::detail {

bool sameView(const ReferenceView& a, const ReferenceView& b) {
    const core::Camera &p = a.camera, &q = b.camera;
    return p.eye == q.eye && p.target == q.target && p.up == q.up && p.fovy == q.fovy && p.near == q.near &&
           p.far == q.far && a.specularModel == b.specularModel && a.mode == b.mode && a.width == b.width &&
           a.height == b.height && a.sceneVersion == b.sceneVersion;
}

ReferenceWorker::ReferenceWorker(const core::Scene& scene, ReferenceRenderer render)
    : scene_(scene), render_(std::move(render)) {
    SD_CHECK(render_ != nullptr);
    thread_ = std::thread([this] { run(); });
}

ReferenceWorker::~ReferenceWorker() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
}

uint64_t ReferenceWorker::request(const ReferenceView& view) {
    uint64_t generation;
    {
        std::lock_guard lock(mutex_);
        wanted_ = view;
        generation = ++wantedGeneration_;
    }
    wake_.notify_all();
    return generation;
}

void ReferenceWorker::setScene(const core::Scene& scene) {
    std::lock_guard lock(mutex_);
    scene_ = scene;
}

bool ReferenceWorker::take(ReferenceImage& out) {
    std::lock_guard lock(mutex_);
    if (!haveResult_) return false;
    out = std::move(result_);
    haveResult_ = false;
    return true;
}

bool ReferenceWorker::busy() {
    std::lock_guard lock(mutex_);
    return working_ || wantedGeneration_ != startedGeneration_;
}

void ReferenceWorker::run() {
    for (;;) {
        ReferenceView view;
        core::Scene base; // copied under the lock: setScene may replace scene_ meanwhile
        uint64_t generation;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stop_ || wantedGeneration_ != startedGeneration_; });
            if (stop_) return;
            view = wanted_;
            base = scene_;
            generation = startedGeneration_ = wantedGeneration_;
            working_ = true;
        }
        for (bool full : {false, true}) {
            ReferenceImage image;
            image.generation = generation;
            image.full = full;
            int factor = full ? 1 : kCoarseFactor;
            core::Scene s = base; // the camera, specular model and size of this view
            s.camera = view.camera;
            s.specularModel = view.specularModel;
            s.width = image.width = std::max(view.width / factor, 1);
            s.height = image.height = std::max(view.height / factor, 1);
            auto start = std::chrono::steady_clock::now();
            try {
                core::Frame frame = render_(s, view.mode);
                image.color = std::move(frame.color);
                image.specular = std::move(frame.specular);
            } catch (const std::exception& e) {
                image.error = e.what();
            }
            image.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            std::lock_guard lock(mutex_);
            bool failed = !image.error.empty();
            result_ = std::move(image);
            haveResult_ = true;
            // A newer view makes the full image of this one useless; a failure ends this view too.
            if (stop_ || failed || wantedGeneration_ != generation) break;
        }
        std::lock_guard lock(mutex_);
        working_ = false;
    }
}

} // namespace gl::detail
