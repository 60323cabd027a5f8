#include "core/progress.h"

#include <cstdio>
#include <cstdlib>
#include <unistd.h>

namespace core {

bool Progress::enabled() {
    return isatty(STDERR_FILENO) && std::getenv("SHADEDIFF_NO_PROGRESS") == nullptr;
}

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)), total_(total ? total : 1), start_(std::chrono::steady_clock::now()),
      enabled_(enabled()) {}

Progress::~Progress() { finish(); }

void Progress::advance(size_t n) {
    size_t done = done_.fetch_add(n) + n;
    if (!enabled_) return;
    int permille = int(1000.0 * double(done) / double(total_));
    int last = lastPermille_.load();
    // Redraw at most every 0.5% so that many threads do not fight over the terminal.
    if (permille >= last + 5 || done >= total_) {
        if (lastPermille_.compare_exchange_strong(last, permille)) draw(done);
    }
}

void Progress::draw(size_t done) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    double frac = std::min(1.0, double(done) / double(total_));
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    double left = frac > 0 ? elapsed * (1 - frac) / frac : 0;
    constexpr int kWidth = 30;
    int filled = int(frac * kWidth);
    std::string bar(size_t(filled), '#');
    bar.append(size_t(kWidth - filled), '-');
    std::fprintf(stderr, "\r%s [%s] %5.1f%%  %.1fs elapsed, ~%.1fs left ", label_.c_str(), bar.c_str(),
                 frac * 100, elapsed, left);
    std::fflush(stderr);
}

void Progress::finish() {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%s done in %.2fs%*s\n", label_.c_str(), elapsed, 40, "");
    std::fflush(stderr);
}

} // namespace core
